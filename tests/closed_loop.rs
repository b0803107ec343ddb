//! Closed-loop behaviour of the law (issue: the control law as a library).

mod common;

use common::*;
use ftc_law::{Controller, Discretization, InertiaEstimate, Parameters};
use ftc_sim::baselines::{BoundaryLayerSlidingMode, PdComputedTorque};
use ftc_sim::bounds;
use ftc_sim::plant::{Disturbance, PlanarArm, Plant};
use ftc_sim::reference::{PointToPoint, Profile, Reference, Sinusoids};
use ftc_sim::{simulate, simulate_with_model, Hold, SimConfig, Trace};

const ACCURACY: f64 = 1e-4;

fn run(
    parameters: &Parameters,
    arm: &PlanarArm,
    reference: &dyn Reference,
    config: &SimConfig,
) -> Trace {
    let mut controller = Controller::new(parameters, &config.v0).unwrap();
    simulate(&mut controller, arm, reference, config).unwrap()
}

#[test]
fn section7_zero_order_hold_is_accurate_and_does_not_chatter() {
    let implicit = section7_run(Discretization::Implicit, Hold::ZeroOrder);
    let explicit = section7_run(Discretization::Explicit, Hold::ZeroOrder);
    let (ours, theirs) = (implicit.summary(), explicit.summary());
    let late_error = implicit.max_error_after(3.0);
    assert!(
        late_error <= ACCURACY,
        "||e|| on [3, 6] s reaches {late_error:e}"
    );
    assert!(
        ours.max_torque_step < 0.5,
        "a torque step of {} N m",
        ours.max_torque_step
    );
    assert!(
        ours.total_variation * 5.0 <= theirs.total_variation,
        "total variation {} against the explicit variant's {}",
        ours.total_variation,
        theirs.total_variation
    );
}

#[test]
fn another_trajectory_point_to_point_then_hold() {
    let reference = PointToPoint {
        start: vec![0.3, -0.4],
        goal: vec![-0.6, 0.9],
        t_start: 0.5,
        duration: 2.5,
        profile: Profile::Smooth,
    };
    let trace = run(
        &Parameters::default(),
        &PlanarArm::section7(),
        &reference,
        &config_for(2, vec![0.5, -0.2], 6.0, Hold::ZeroOrder),
    );
    let late_error = trace.max_error_after(3.0);
    assert!(
        late_error <= ACCURACY,
        "||e|| on [3, 6] s reaches {late_error:e}"
    );
}

#[test]
fn arm_parameters_varied_by_30_percent_within_declared_bounds() {
    let scales = [0.7, 1.3];
    let mut variants = Vec::new();
    for &mass in &scales {
        for &length in &scales {
            for &rotor in &scales {
                let mut arm = PlanarArm::section7();
                for link in &mut arm.links {
                    *link = ftc_sim::plant::Link::rod(
                        link.mass * mass,
                        link.length * length,
                        link.rotor_inertia * rotor,
                    );
                }
                variants.push(arm);
            }
        }
    }
    // One declared parameter set that covers the whole family.
    let family: Vec<_> = variants
        .iter()
        .map(|arm| parameters_for(arm, 6.0).0)
        .collect();
    let declared = Parameters {
        lambda_min_inv_m: family
            .iter()
            .map(|p| p.lambda_min_inv_m)
            .fold(f64::INFINITY, f64::min),
        lambda_max_inv_m: family
            .iter()
            .map(|p| p.lambda_max_inv_m)
            .fold(0.0, f64::max),
        c3: family.iter().map(|p| p.c3).fold(0.0, f64::max),
        c4: family.iter().map(|p| p.c4).fold(0.0, f64::max),
        c5: family.iter().map(|p| p.c5).fold(0.0, f64::max),
        ..family[0].clone()
    };
    for arm in &variants {
        let trace = run(
            &declared,
            arm,
            &Sinusoids::section7(),
            &SimConfig::section7(Hold::ZeroOrder),
        );
        let late_error = trace.max_error_after(3.0);
        assert!(
            late_error <= ACCURACY,
            "{:?}: ||e|| on [3, 6] s reaches {late_error:e}",
            arm.links
        );
    }
}

/// Growth like t^1.5 under a zero-order hold, like t^2 (to 20 N m at 6 s) under a
/// first-order hold; under a zero-order hold t^2 growth ends near 2e-4 (README).
#[test]
fn faster_growing_disturbance() {
    for (growth_power, hold, grows_to) in
        [(1.5, Hold::ZeroOrder, 7.0), (2.0, Hold::FirstOrder, 20.0)]
    {
        let mut arm = PlanarArm::section7();
        arm.disturbance = Disturbance {
            growth_power,
            ..Disturbance::section7()
        };
        let (parameters, _) = parameters_for(&arm, 6.0);
        let trace = run(
            &parameters,
            &arm,
            &Sinusoids::section7(),
            &SimConfig::section7(hold),
        );
        let peak_disturbance = arm.disturbance.evaluate(6.0, &[0.0, 0.0]).norm();
        assert!(
            peak_disturbance > grows_to,
            "the disturbance grows to {peak_disturbance} N m"
        );
        let late_error = trace.max_error_after(3.0);
        assert!(
            late_error <= ACCURACY,
            "t^{growth_power}, {hold:?}: ||e|| on [3, 6] s reaches {late_error:e}"
        );
    }
}

#[test]
fn seven_link_arm_with_sampled_bounds() {
    let arm = seven_link_arm();
    let (parameters, sampled) = parameters_for(&arm, 6.0);
    assert!(
        sampled.scalar_rho() < 0.95,
        "scalar rho {}",
        sampled.scalar_rho()
    );
    assert_eq!(arm.dof(), 7);
    let reference = joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.1).collect();
    let trace = run(
        &parameters,
        &arm,
        &reference,
        &config_for(7, q0, 6.0, Hold::ZeroOrder),
    );
    let late_error = trace.max_error_after(3.0);
    assert!(
        late_error <= ACCURACY,
        "||e|| on [3, 6] s reaches {late_error:e}"
    );
}

#[test]
fn from_zero_error_the_sliding_variable_and_the_error_stay_zero() {
    let arm = PlanarArm::section7();
    let reference = Sinusoids::section7();
    let r0 = reference.sample(0.0);
    let v0 = exact_initial_torque(&arm, &r0);
    let config = SimConfig {
        q0: r0.q.clone(),
        qdot0: r0.qdot.clone(),
        v0: v0.clone(),
        ..SimConfig::section7(Hold::FirstOrder)
    };
    let trace = run(&Parameters::default(), &arm, &reference, &config);
    let peak_error = trace.summary().peak_error;
    assert!(
        peak_error < 1e-6,
        "||e|| reaches {peak_error:e} from a zero-error start"
    );
    // Sampled, s = 0 means: no step leaves more than one step's worth of the
    // worst-case uncertainty, ||s|| <= h kappa.
    let h = 1e-3;
    for sample in trace.samples.iter().filter(|s| s.s().is_some()) {
        let s_norm = ftc_law::norm(sample.s().unwrap());
        let kappa = sample.kappa.unwrap();
        assert!(
            s_norm <= h * kappa,
            "t = {}: ||s|| = {s_norm:e} > h kappa = {:e}",
            sample.t,
            h * kappa
        );
    }
}

#[test]
fn from_a_perturbed_start_the_error_reaches_1e6_in_finite_time_and_pd_does_not() {
    let arm = PlanarArm::section7();
    let reference = Sinusoids::section7();
    let config = SimConfig::section7(Hold::FirstOrder);
    let ours = run(&Parameters::default(), &arm, &reference, &config);
    let settled = ours.settling_time(1e-6).expect("||e|| ends below 1e-6");
    assert!(
        settled < 4.0,
        "||e|| stays below 1e-6 only from t = {settled} s"
    );
    assert!(ours.max_error_after(settled) <= 1e-6);

    let parameters = Parameters::default();
    let mut pd = PdComputedTorque::new(2, parameters.mu(), 10.0);
    let pd_trace = simulate(&mut pd, &arm, &reference, &config).unwrap();
    let (our_final, pd_final) = (ours.summary().final_error, pd_trace.summary().final_error);
    assert!(
        pd_final >= 100.0 * our_final,
        "PD ends at {pd_final:e}, the law at {our_final:e}"
    );
}

#[test]
fn boundary_layer_sliding_mode_stays_bounded_but_is_less_accurate() {
    let arm = PlanarArm::section7();
    let parameters = Parameters::default();
    let mut smc = BoundaryLayerSlidingMode::new(
        2,
        parameters.lambda_min_inv_m,
        parameters.lambda_max_inv_m,
        10.0,
        0.05,
        1.0,
        25.0,
        (0.5 * 2f64.sqrt(), 0.5 * 2f64.sqrt()),
    );
    let config = SimConfig::section7(Hold::ZeroOrder);
    let smc_trace = simulate(&mut smc, &arm, &Sinusoids::section7(), &config).unwrap();
    let ours = section7_run(Discretization::Implicit, Hold::ZeroOrder);
    let (smc_late, our_late) = (smc_trace.max_error_after(3.0), ours.max_error_after(3.0));
    assert!(
        smc_late < 0.1,
        "the boundary-layer law is not even bounded: {smc_late}"
    );
    assert!(
        smc_late > 10.0 * our_late,
        "boundary layer {smc_late:e}, law {our_late:e}"
    );
}

/// A 7-link arm whose last links weigh a hundredth of the first: `M` is so badly
/// conditioned that `mu I` is useless (the loop diverges), while a nominal model
/// whose link masses are off by up to 20 % supplies `M_hat` and `F_hat` and keeps
/// `||e|| <= 1e-3` on [3 s, 6 s] and below 1e-4 at the end, at h = 1 ms.
#[test]
fn light_distal_links_need_the_nominal_model() {
    let arm = PlanarArm::tapered(7, 4.0, 0.01f64.powf(1.0 / 6.0), 0.5, 0.85, 0.002);
    assert!((arm.links[6].mass / arm.links[0].mass - 0.01).abs() < 1e-9);
    let (scalar, sampled) = parameters_for(&arm, 6.0);
    let scalar_rho = sampled.scalar_rho();
    assert!(scalar_rho > 0.99, "scalar rho {scalar_rho}");

    let reference = joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.05).collect();
    let config = config_for(7, q0, 6.0, Hold::ZeroOrder);

    let mut scalar_controller = Controller::new(&scalar, &config.v0).unwrap();
    let scalar_outcome = simulate(&mut scalar_controller, &arm, &reference, &config)
        .map(|trace| trace.max_error_after(3.0));
    assert!(
        !matches!(scalar_outcome, Ok(late) if late < 0.1),
        "the scalar estimate should fail here, it gave {scalar_outcome:?}"
    );

    // Errors all in one direction (rho certified below 1), then of mixed sign
    // (the sampled rho exceeds 1: the bound (9) is not certified, the loop holds).
    let same_direction = [1.2, 1.15, 1.2, 1.1, 1.2, 1.05, 1.2];
    let mixed = [1.2, 0.8, 1.15, 0.85, 1.2, 0.8, 1.1];
    for (errors, certified) in [(same_direction, true), (mixed, false)] {
        let mut nominal = arm.clone();
        for (link, error) in nominal.links.iter_mut().zip(errors) {
            link.mass *= error;
            link.inertia *= error;
        }
        let model_rho = bounds::nominal_model_rho(&arm, &nominal, 400, 3);
        assert_eq!(
            model_rho < 1.0,
            certified,
            "model rho {model_rho} for {errors:?}"
        );
        let with_model = Parameters {
            inertia_estimate: InertiaEstimate::Model,
            rho_model: (model_rho * 1.2).min(0.9),
            ..scalar.clone()
        };
        let mut controller = Controller::new(&with_model, &config.v0).unwrap();
        let trace = simulate_with_model(
            &mut controller,
            &arm,
            Some(&nominal as &dyn Plant),
            &reference,
            &config,
        )
        .unwrap();
        let (late, last) = (trace.max_error_after(3.0), trace.summary().final_error);
        assert!(
            late <= 1e-3,
            "{errors:?}: ||e|| on [3, 6] s reaches {late:e}"
        );
        assert!(last <= 1e-4, "{errors:?}: ||e|| ends at {last:e}");
    }
}
