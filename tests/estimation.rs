//! The FMU with joint acceleration and the reference's derivatives estimated
//! by robust exact differentiators, in the closed loop of docs/law.md
//! section 7 (first-order hold, 6 s).

mod common;

use finite_time_controller::fmu_controller::FmuController;
use ftc_law::{Estimation, Parameters, Source};
use ftc_master::Fmu;
use ftc_sim::plant::PlanarArm;
use ftc_sim::reference::{Reference, Sinusoids};
use ftc_sim::{simulate, Hold, SimConfig, StepSchedule, Trace};

fn parameters(acceleration: Source, reference: Source) -> Parameters {
    Parameters {
        estimation: Estimation {
            acceleration,
            reference,
            ..Estimation::default()
        },
        ..Parameters::default()
    }
}

fn run(fmu: &Fmu, parameters: &Parameters, h: f64, used: &mut Vec<Vec<f64>>) -> Trace {
    let slave = fmu.instantiate("estimating", false).unwrap();
    let mut controller = FmuController::new(fmu, &slave, parameters, &[0.0, 0.0]).unwrap();
    let config = SimConfig {
        steps: StepSchedule::Fixed(h),
        substeps: 4,
        ..SimConfig::section7(Hold::FirstOrder)
    };
    let trace = simulate(
        &mut controller,
        &PlanarArm::section7(),
        &Sinusoids::section7(),
        &config,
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
        &parameters(Source::Input, Source::Estimated),
        1e-3,
        &mut used,
    );
    let exact = run(
        &fmu,
        &parameters(Source::Input, Source::Input),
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
    let both = parameters(Source::Estimated, Source::Estimated);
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
fn rollback_with_differentiators_is_bit_identical() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = fmu.instantiate("rollback", false).unwrap();
    let _controller = FmuController::new(
        &fmu,
        &slave,
        &parameters(Source::Estimated, Source::Estimated),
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
