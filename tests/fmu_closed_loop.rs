//! The packaged FMU, loaded through the Rust master, meets the library's bounds.

mod common;

use common::*;
use finite_time_controller::demo::cosimulate_section7;
use finite_time_controller::fmu_controller::FmuController;
use ftc_law::{Controller, Discretization, Parameters};
use ftc_master::Fmu;
use ftc_sim::reference::Reference;
use ftc_sim::{simulate, Hold, SimConfig, StepSchedule};

#[test]
fn two_joint_fmu_meets_the_library_bounds_and_reproduces_the_library() {
    let packaged = package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    assert_eq!(finite_time_controller::fmu_controller::joints(&fmu), 2);
    let implicit = cosimulate_section7(&fmu, &Parameters::default(), Hold::ZeroOrder).unwrap();
    let explicit = Parameters {
        discretization: Discretization::Explicit,
        ..Parameters::default()
    };
    let explicit = cosimulate_section7(&fmu, &explicit, Hold::ZeroOrder).unwrap();
    let (ours, theirs) = (implicit.summary(), explicit.summary());
    assert!(
        implicit.max_error_after(3.0) <= 1e-4,
        "{:e}",
        implicit.max_error_after(3.0)
    );
    assert!(ours.max_torque_step < 0.5);
    assert!(ours.total_variation * 5.0 <= theirs.total_variation);

    // The FMU is the library's law, bit for bit.
    let library = section7_run(Discretization::Implicit, Hold::ZeroOrder);
    assert_eq!(implicit.samples.len(), library.samples.len());
    for (a, b) in implicit.samples.iter().zip(&library.samples) {
        assert_eq!(a.v(), b.v(), "torques differ at t = {}", a.t);
    }

    let first_order = cosimulate_section7(&fmu, &Parameters::default(), Hold::FirstOrder).unwrap();
    let settled = first_order
        .settling_time(1e-6)
        .expect("||e|| ends below 1e-6");
    assert!(settled < 4.0, "below 1e-6 only from {settled} s");
}

#[test]
fn seven_joint_fmu_meets_the_bound() {
    let packaged = package(7);
    let fmu = Fmu::load(&packaged.path).unwrap();
    assert_eq!(finite_time_controller::fmu_controller::joints(&fmu), 7);
    let arm = seven_link_arm();
    let (parameters, _) = parameters_for(&arm, 6.0);
    let reference = joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.1).collect();
    let config = config_for(7, q0, 6.0, Hold::ZeroOrder);
    let slave = fmu.instantiate("seven", false).unwrap();
    let mut controller = FmuController::new(&fmu, &slave, &parameters, &config.v0).unwrap();
    let through_fmu = simulate(&mut controller, &arm, &reference, &config).unwrap();
    let late = through_fmu.max_error_after(3.0);
    assert!(late <= 1e-4, "||e|| on [3, 6] s reaches {late:e}");

    let mut library = Controller::new(&parameters, &config.v0).unwrap();
    let direct = simulate(&mut library, &arm, &reference, &config).unwrap();
    assert_eq!(
        through_fmu.samples.last().unwrap().v(),
        direct.samples.last().unwrap().v()
    );
}

#[test]
fn variable_communication_steps() {
    let packaged = package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = fmu.instantiate("variable", false).unwrap();
    let mut controller =
        FmuController::new(&fmu, &slave, &Parameters::default(), &[0.0, 0.0]).unwrap();
    let config = SimConfig {
        steps: StepSchedule::Variable {
            min: 2e-4,
            max: 1.5e-3,
            seed: 11,
        },
        ..SimConfig::section7(Hold::FirstOrder)
    };
    let trace = simulate(
        &mut controller,
        &ftc_sim::plant::PlanarArm::section7(),
        &ftc_sim::reference::Sinusoids::section7(),
        &config,
    )
    .unwrap();
    let steps: Vec<f64> = trace.samples.windows(2).map(|w| w[1].t - w[0].t).collect();
    let (shortest, longest) = steps
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), h| (a.min(*h), b.max(*h)));
    assert!(
        longest > 3.0 * shortest,
        "steps from {shortest} to {longest}"
    );
    let late = trace.max_error_after(3.0);
    assert!(late <= 1e-4, "||e|| on [3, 6] s reaches {late:e}");
    assert_eq!(
        slave.last_successful_time().unwrap(),
        trace.samples.last().unwrap().t
    );
}
