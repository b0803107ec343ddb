//! The coupling a Jacobi master makes: the arm reports `q''` under the torque of
//! the step that just ended (zero-order hold), and `acceleration_timing = 1`
//! tells the FMU so; and the warning an FMU gives before its loop diverges.

mod common;

use common::*;
use finite_time_controller::fmu_controller::FmuController;
use ftc_fmi2::Status;
use ftc_law::{AccelerationTiming, Parameters};
use ftc_master::{Fmu, LogRecord};
use ftc_sim::plant::PlanarArm;
use ftc_sim::reference::{Reference, Sinusoids};
use ftc_sim::{simulate, Hold, SimConfig, Trace};

/// The closed loop through the FMU, and what the FMU logged.
fn through_fmu(
    fmu: &Fmu,
    parameters: &Parameters,
    arm: &PlanarArm,
    reference: &dyn Reference,
    config: &SimConfig,
) -> (Result<Trace, String>, Vec<LogRecord>) {
    let slave = fmu.instantiate("jacobi", false).unwrap();
    let trace = FmuController::new(fmu, &slave, parameters, &config.v0)
        .and_then(|mut c| simulate(&mut c, arm, reference, config).map_err(|e| e.to_string()));
    (trace, slave.log())
}

/// `q''` as an arm FMU reports it after its step: under the torque it held.
fn reported_after_the_step(config: SimConfig) -> SimConfig {
    SimConfig {
        acceleration_timing: AccelerationTiming::PreviousTorque,
        ..config
    }
}

fn warnings(log: &[LogRecord]) -> Vec<&str> {
    log.iter()
        .filter(|r| r.status == Status::Warning)
        .map(|r| r.message.as_str())
        .collect()
}

fn timed(base: &Parameters, timing: AccelerationTiming) -> Parameters {
    Parameters {
        acceleration_timing: timing,
        ..base.clone()
    }
}

#[test]
fn two_joint_arm_under_a_jacobi_master() {
    let packaged = package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let config = reported_after_the_step(SimConfig::section7(Hold::ZeroOrder));
    let run = |timing| {
        let parameters = timed(&Parameters::default(), timing);
        let (trace, log) = through_fmu(
            &fmu,
            &parameters,
            &PlanarArm::section7(),
            &Sinusoids::section7(),
            &config,
        );
        assert!(warnings(&log).is_empty(), "{log:?}");
        trace.unwrap()
    };
    let (naive, told) = (
        run(AccelerationTiming::Current),
        run(AccelerationTiming::PreviousTorque),
    );
    let (naive_late, told_late) = (naive.max_error_after(3.0), told.max_error_after(3.0));
    assert!(told_late <= 2e-5, "||e|| on [3, 6] s: {told_late:e}");
    assert!(
        told_late < naive_late,
        "{told_late:e} against {naive_late:e}"
    );
    assert!(told.summary().max_torque_step <= 0.3);
}

/// One run of the tests' 7-joint arm: largest torque step, `||e||` on
/// [3 s, end], and the warnings the FMU logged.
struct SevenJointRun {
    torque_step: f64,
    late: f64,
    warnings: Vec<String>,
}

/// The 7-joint arm through its FMU, told `acceleration_timing = 0` and then
/// 1, with the arm reporting its `q''` under the torque `reported` says.
fn seven_joint_runs(reported: AccelerationTiming) -> [SevenJointRun; 2] {
    let packaged = package(7);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let arm = seven_link_arm();
    let (base, _) = parameters_for(&arm, 6.0);
    let reference = joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.1).collect();
    let config = SimConfig {
        acceleration_timing: reported,
        ..config_for(7, q0, 6.0, Hold::ZeroOrder)
    };
    [
        AccelerationTiming::Current,
        AccelerationTiming::PreviousTorque,
    ]
    .map(|timing| {
        let (trace, log) = through_fmu(&fmu, &timed(&base, timing), &arm, &reference, &config);
        let (torque_step, late) = trace.unwrap().summary_and_late();
        SevenJointRun {
            torque_step,
            late,
            warnings: warnings(&log).into_iter().map(String::from).collect(),
        }
    })
}

#[test]
fn seven_joint_arm_under_a_jacobi_master() {
    let [naive, told] = seven_joint_runs(AccelerationTiming::PreviousTorque);
    assert!(
        naive.torque_step > 10.0,
        "the uncorrected torque should chatter"
    );
    assert_chatter_announced(&naive.warnings);
    assert!(told.warnings.is_empty(), "{:?}", told.warnings);
    assert!(
        told.torque_step <= 1.0,
        "largest torque step {} N m",
        told.torque_step
    );
    assert!(told.late <= 5e-3, "||e|| on [3, 6] s: {:e}", told.late);
}

/// One warning, that the torque chatters, naming acceleration_timing among
/// the causes, at the end of the first window (59 ms: the windows start
/// after the first ten steps).
fn assert_chatter_announced(warned: &[String]) {
    assert_eq!(warned.len(), 1, "one warning, not {warned:?}");
    assert!(warned[0].contains("at t = 0.059"), "{}", warned[0]);
    assert!(
        warned[0].contains("the torque chatters") && warned[0].contains("acceleration_timing"),
        "{}",
        warned[0]
    );
}

trait SummaryAndLate {
    /// The largest torque step and the largest `||e||` on [3 s, end].
    fn summary_and_late(&self) -> (f64, f64);
}

impl SummaryAndLate for Trace {
    fn summary_and_late(&self) -> (f64, f64) {
        (self.summary().max_torque_step, self.max_error_after(3.0))
    }
}

/// The light-distal 7-link arm of `tests/closed_loop.rs` with the scalar
/// estimate (`rho` 0.9994): the loop diverges, and the FMU says so first.
#[test]
fn a_diverging_loop_is_announced_before_it_fails() {
    let packaged = package(7);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let arm = PlanarArm::tapered(7, 4.0, 0.01f64.powf(1.0 / 6.0), 0.5, 0.85, 0.002);
    let (scalar, _) = parameters_for(&arm, 6.0);
    let reference = joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.05).collect();
    let config = config_for(7, q0, 6.0, Hold::ZeroOrder);
    let (trace, log) = through_fmu(&fmu, &scalar, &arm, &reference, &config);
    assert!(trace.is_err(), "this loop should diverge");
    let warned = warnings(&log);
    assert_eq!(warned.len(), 1, "one warning, not {warned:?}");
    let message = warned[0];
    for cause in [
        "declared bounds",
        "acceleration_timing",
        "rho near 1",
        "M_hat",
    ] {
        assert!(message.contains(cause), "{message}");
    }
    // Said while the arm was still finite: the failure is the plant's divergence.
    let t_warned: f64 = message
        .strip_prefix("fmi2DoStep: at t = ")
        .and_then(|rest| rest.split(':').next())
        .and_then(|t| t.parse().ok())
        .unwrap();
    let failure = trace.unwrap_err();
    let t_failed: f64 = failure
        .split("t = ")
        .nth(1)
        .and_then(|rest| rest.split(':').next())
        .and_then(|t| t.parse().ok())
        .unwrap();
    println!("warned at {t_warned} s, failed at {t_failed} s: {message}");
    assert!(
        t_warned + 1.0 < t_failed,
        "warned at {t_warned} s, failed at {t_failed} s"
    );
}

/// The FMU starts with `acceleration_timing = 2`, inferred: in a loop that
/// hands the acceleration under the torque acting from now on it gives what
/// 0 gives, where 1 pays for it.
#[test]
fn the_default_infers_what_a_loop_handing_the_current_acceleration_needs() {
    let packaged = package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    assert_eq!(integer_start(&fmu, "acceleration_timing"), 2);

    let config = SimConfig::section7(Hold::ZeroOrder);
    let run = |timing| {
        let parameters = timed(&Parameters::default(), timing);
        let arm = PlanarArm::section7();
        let (trace, _) = through_fmu(&fmu, &parameters, &arm, &Sinusoids::section7(), &config);
        trace.unwrap().summary_and_late()
    };
    let (_, right) = run(AccelerationTiming::Current);
    let (_, wrong) = run(AccelerationTiming::PreviousTorque);
    let (_, inferred) = run(AccelerationTiming::Inferred);
    println!("current q'', 2 joints: {right:e} told 0, {wrong:e} told 1, {inferred:e} inferred");
    assert!(wrong > 5.0 * right, "{wrong:e} against {right:e}");
    assert!(inferred <= 1.1 * right, "{inferred:e} against {right:e}");

    let [right, wrong] = seven_joint_runs(AccelerationTiming::Current);
    println!(
        "current q'', 7 joints: {:e} ({} N m) told 0, {:e} ({} N m) told 1",
        right.late, right.torque_step, wrong.late, wrong.torque_step
    );
    assert!(right.warnings.is_empty(), "{:?}", right.warnings);
    assert!(right.late <= 1e-4 && right.torque_step <= 1.0);
    assert_chatter_announced(&wrong.warnings);
    assert!(
        wrong.torque_step > 10.0,
        "the torque should chatter: {} N m",
        wrong.torque_step
    );
}

/// The identified response under the wrong timing (the loop hands the
/// acceleration under the torque acting from now on) learns the wrong jumps:
/// the loop diverges, and the FMU says so first.
#[test]
fn an_identified_response_under_the_wrong_timing_is_announced_before_it_fails() {
    let packaged = package(7);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let arm = seven_link_arm();
    let (base, _) = parameters_for(&arm, 6.0);
    let parameters = Parameters {
        jump_estimate: ftc_law::JumpEstimate::Identified,
        ..timed(&base, AccelerationTiming::PreviousTorque)
    };
    let reference = joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.1).collect();
    let config = config_for(7, q0, 6.0, Hold::ZeroOrder);
    let (trace, log) = through_fmu(&fmu, &parameters, &arm, &reference, &config);
    let failure = trace.expect_err("this loop should diverge");
    let warned: Vec<String> = warnings(&log).into_iter().map(String::from).collect();
    println!("{failure}; {}", warned.first().map_or("", |w| &w[..60]));
    assert_chatter_announced(&warned);
}
