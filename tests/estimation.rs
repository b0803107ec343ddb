//! The FMU with joint acceleration and the reference's derivatives estimated
//! by robust exact differentiators, in the closed loop of docs/law.md
//! section 7 (first-order hold, 6 s).

mod common;

use finite_time_controller::fmu_controller::FmuController;
use ftc_law::{AccelerationSource, Estimation, Parameters, Source};
use ftc_master::Fmu;
use ftc_sim::plant::PlanarArm;
use ftc_sim::reference::{Reference, Sinusoids};
use ftc_sim::{simulate, Hold, MeasurementNoise, SimConfig, StepSchedule, Trace};

fn parameters(acceleration: AccelerationSource, reference: Source) -> Parameters {
    Parameters {
        estimation: Estimation {
            acceleration,
            reference,
            ..Estimation::default()
        },
        ..Parameters::default()
    }
}

/// The closed loop of the 2-DOF scenario through a fresh instance of `fmu`,
/// and what the law used at the last step for joint 1: the acceleration and
/// the reference's three derivatives.
fn closed_loop(fmu: &Fmu, parameters: &Parameters, config: &SimConfig) -> (Trace, Vec<f64>) {
    let slave = fmu.instantiate("estimating", false).unwrap();
    let mut controller = FmuController::new(fmu, &slave, parameters, &[0.0, 0.0]).unwrap();
    let trace = simulate(
        &mut controller,
        &PlanarArm::section7(),
        &Sinusoids::section7(),
        config,
    )
    .unwrap();
    let names = [
        "qddot_used[1]",
        "q_d_dot_used[1]",
        "q_d_ddot_used[1]",
        "q_d_dddot_used[1]",
    ];
    let references = fmu.value_references(&names).unwrap();
    let mut values = vec![0.0; names.len()];
    slave.get_real(&references, &mut values).unwrap();
    (trace, values)
}

/// First-order hold, 4 RK4 sub-steps, the step `h`.
fn config(h: f64) -> SimConfig {
    SimConfig {
        steps: StepSchedule::Fixed(h),
        substeps: 4,
        ..SimConfig::section7(Hold::FirstOrder)
    }
}

fn run(fmu: &Fmu, parameters: &Parameters, h: f64, used: &mut Vec<Vec<f64>>) -> Trace {
    let (trace, values) = closed_loop(fmu, parameters, &config(h));
    used.push(values);
    trace
}

#[test]
fn estimated_reference_derivatives_are_as_good_as_exact_ones() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let mut used = Vec::new();
    let estimated = run(
        &fmu,
        &parameters(AccelerationSource::Input, Source::Estimated),
        1e-3,
        &mut used,
    );
    let exact = run(
        &fmu,
        &parameters(AccelerationSource::Input, Source::Input),
        1e-3,
        &mut used,
    );
    let (late, exact_late) = (estimated.max_error_after(4.0), exact.max_error_after(4.0));
    assert!(late <= 1e-6, "||e|| on [4, 6] s reaches {late:e}");
    assert!(
        late <= 10.0 * exact_late,
        "estimated {late:e} against exact {exact_late:e}"
    );
    // The last step started at 6 - h: the estimates used then match the true derivatives.
    let truth = Sinusoids::section7().sample(6.0 - 1e-3);
    let [_, dot, ddot, dddot] = used[0][..] else {
        unreachable!()
    };
    assert!(
        (dot - truth.qdot[0]).abs() < 1e-4
            && (ddot - truth.qddot[0]).abs() < 1e-3
            && (dddot - truth.qdddot[0]).abs() < 1e-2,
        "{:?}",
        used[0]
    );
    // With inputs, the outputs report the inputs themselves (the last step's time
    // is the master's sum of steps, not exactly 6 - h).
    for (reported, input) in
        used[1][1..]
            .iter()
            .zip([truth.qdot[0], truth.qddot[0], truth.qdddot[0]])
    {
        assert!(
            (reported - input).abs() < 1e-9,
            "{reported} against {input}"
        );
    }
}

#[test]
fn estimated_acceleration_tracks_with_an_error_that_shrinks_with_h() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let mut used = Vec::new();
    let both = parameters(AccelerationSource::Differentiator, Source::Estimated);
    let coarse = run(&fmu, &both, 1e-3, &mut used).max_error_after(4.0);
    let fine = run(&fmu, &both, 2.5e-4, &mut used).max_error_after(4.0);
    assert!(
        coarse <= 1e-2,
        "h = 1 ms: ||e|| on [4, 6] s reaches {coarse:e}"
    );
    assert!(
        fine <= 1e-3,
        "h = 0.25 ms: ||e|| on [4, 6] s reaches {fine:e}"
    );
    assert!(
        coarse / fine > 4.0,
        "four times finer steps, error {coarse:e} -> {fine:e}"
    );
}

#[test]
fn rollback_with_estimators_is_bit_identical() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    for acceleration in [
        AccelerationSource::Differentiator,
        AccelerationSource::StepMeans,
    ] {
        rollback(&fmu, acceleration);
    }
}

fn rollback(fmu: &Fmu, acceleration: AccelerationSource) {
    let slave = fmu.instantiate("rollback", false).unwrap();
    let _controller = FmuController::new(
        fmu,
        &slave,
        &parameters(acceleration, Source::Estimated),
        &[0.0, 0.0],
    )
    .unwrap();
    let q1 = fmu.value_reference("qdot[1]").unwrap();
    let used = fmu.value_reference("qddot_used[1]").unwrap();
    let step = |k: usize| {
        slave.set_real(&[q1], &[(k as f64 * 1e-2).sin()]).unwrap();
        slave.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        let mut x = [0.0];
        slave.get_real(&[used], &mut x).unwrap();
        x[0]
    };
    for k in 0..100 {
        step(k);
    }
    let saved = slave.get_state().unwrap();
    let first: Vec<f64> = (100..200).map(step).collect();
    slave.set_state(&saved).unwrap();
    let again: Vec<f64> = (100..200).map(step).collect();
    assert_eq!(first, again);
    assert!(first.iter().any(|x| *x != 0.0), "the estimate moves");
}

/// The closed loop with uniform noise of amplitude `eps` on the measured `q`
/// and `q'`, h = 1 ms.
fn noisy_run(fmu: &Fmu, acceleration: AccelerationSource, eps: f64) -> Trace {
    let config = SimConfig {
        noise: MeasurementNoise {
            position: eps,
            velocity: eps,
            seed: 7,
        },
        ..config(1e-3)
    };
    closed_loop(fmu, &parameters(acceleration, Source::Input), &config).0
}

/// The mean acceleration over each step, carried to its end with the law's
/// own torque changes, tracks almost as well as a measured `q''`, far better
/// than the differentiator, and its error shrinks with `h`.
#[test]
fn step_means_track_almost_as_well_as_a_measured_acceleration() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let mut used = Vec::new();
    let means = parameters(AccelerationSource::StepMeans, Source::Input);
    let differentiator = parameters(AccelerationSource::Differentiator, Source::Input);
    let coarse = run(&fmu, &means, 1e-3, &mut used).max_error_after(4.0);
    let fine = run(&fmu, &means, 2.5e-4, &mut used).max_error_after(4.0);
    let differentiated = run(&fmu, &differentiator, 1e-3, &mut used).max_error_after(4.0);
    println!(
        "step means: h = 1 ms {coarse:e}, h = 0.25 ms {fine:e}; differentiator {differentiated:e}"
    );
    assert!(
        coarse <= 2e-5,
        "h = 1 ms: ||e|| on [4, 6] s reaches {coarse:e}"
    );
    assert!(
        coarse * 100.0 <= differentiated,
        "{coarse:e} against the differentiator's {differentiated:e}"
    );
    assert!(fine <= 3e-6, "h = 0.25 ms: {fine:e}");
    assert!(coarse / fine > 4.0, "{coarse:e} -> {fine:e}");
}

/// Velocity noise enters the step means as about `3 eps / h`: the error stays
/// small, the torque's total variation grows with the noise.
#[test]
fn with_noise_step_means_keep_the_error_small() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    for (eps, bound, variation) in [(1e-5, 2e-5, 500.0), (1e-4, 1e-4, 2000.0)] {
        let means = noisy_run(&fmu, AccelerationSource::StepMeans, eps);
        let differentiated = noisy_run(&fmu, AccelerationSource::Differentiator, eps);
        let (late, total) = (means.max_error_after(4.0), means.summary().total_variation);
        println!(
            "eps {eps:e}: step means {late:e} ({total:.0} N m), differentiator {:e} ({:.0} N m)",
            differentiated.max_error_after(4.0),
            differentiated.summary().total_variation
        );
        assert!(late <= bound, "eps {eps:e}: {late:e}");
        assert!(late < differentiated.max_error_after(4.0));
        assert!(
            total <= variation,
            "eps {eps:e}: total variation {total} N m"
        );
    }
}
