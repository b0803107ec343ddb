//! The loop users build: the controller FMU and the arm FMU coupled by a
//! master, in Jacobi order (the arm's `qddot` is the one of the step just
//! ended) and in Gauss-Seidel order (read after the arm got the current
//! torque); and the master's refusals of connections it cannot make.

mod common;

use common::*;
use finite_time_controller::cosimulation::{plant_package, through_pair, ARM, CONTROLLER};
use finite_time_controller::scenario::Scenario;
use ftc_law::{AccelerationSource, AccelerationTiming, JumpEstimate, Parameters};
use ftc_master::{Component, Connection, Coupling, Fmu, Port, System};
use ftc_sim::reference::Reference;
use ftc_sim::{simulate, Hold, SimConfig, Trace};
use std::path::Path;

fn section7() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/two_link_sines.json");
    Scenario::load(&path).unwrap()
}

/// The arm FMU of `scenario`, written into `folder`.
fn arm_fmu(scenario: &Scenario, folder: &Path) -> Fmu {
    let path = folder.join("ArmPlant.fmu");
    ftc_packaging::write_plant_fmu(&plant_package(scenario), Path::new("."), &path).unwrap();
    Fmu::load(&path).unwrap()
}

fn timed(base: &Parameters, timing: AccelerationTiming) -> Parameters {
    Parameters {
        acceleration_timing: timing,
        ..base.clone()
    }
}

struct Pair {
    _folder: tempfile::TempDir,
    _packaged: PackagedFmu,
    controller: Fmu,
    arm: Fmu,
}

fn pair(scenario: &Scenario) -> Pair {
    let folder = tempfile::tempdir().unwrap();
    let arm = arm_fmu(scenario, folder.path());
    let packaged = package(scenario.dof());
    Pair {
        controller: Fmu::load(&packaged.path).unwrap(),
        arm,
        _folder: folder,
        _packaged: packaged,
    }
}

fn run(pair: &Pair, scenario: &Scenario, timing: AccelerationTiming, coupling: Coupling) -> Trace {
    let parameters = timed(&scenario.parameters, timing);
    through_pair(
        &pair.controller,
        &pair.arm,
        scenario,
        &parameters,
        coupling,
        &mut |_| {},
    )
    .unwrap()
}

/// The scenario's pair under a Jacobi master, told so.
fn jacobi(pair: &Pair, scenario: &Scenario) -> Trace {
    run(
        pair,
        scenario,
        AccelerationTiming::PreviousTorque,
        Coupling::Jacobi,
    )
}

/// The scenario's pair under a Gauss-Seidel master, told so.
fn gauss_seidel(pair: &Pair, scenario: &Scenario) -> Trace {
    run(
        pair,
        scenario,
        AccelerationTiming::Current,
        Coupling::GaussSeidel,
    )
}

#[test]
fn two_joint_pair_under_a_jacobi_master() {
    let scenario = section7();
    let pair = pair(&scenario);
    let naive = run(
        &pair,
        &scenario,
        AccelerationTiming::Current,
        Coupling::Jacobi,
    );
    let told = jacobi(&pair, &scenario);
    let (naive_late, told_late) = (naive.max_error_after(3.0), told.max_error_after(3.0));
    println!("Jacobi, 2 joints: ||e|| on [3, 6] s {told_late:e} told, {naive_late:e} not told");
    assert!(told_late <= 1e-4, "||e|| on [3, 6] s: {told_late:e}");
    assert!(
        told_late < naive_late,
        "{told_late:e} against {naive_late:e}"
    );
    assert!(told.summary().max_torque_step <= 1.0);
}

#[test]
fn two_joint_pair_under_a_gauss_seidel_master() {
    let scenario = section7();
    let pair = pair(&scenario);
    let trace = gauss_seidel(&pair, &scenario);
    let late = trace.max_error_after(3.0);
    println!("Gauss-Seidel, 2 joints: ||e|| on [3, 6] s {late:e}");
    assert!(late <= 2e-5, "||e|| on [3, 6] s: {late:e}");
    assert!(trace.summary().max_torque_step <= 1.0);
}

/// Most arms measure no acceleration: the controller estimates it from `qdot`
/// in the coupling users build. The step means (`acceleration_source = 2`)
/// track to the measured figures; the differentiator stays near 5e-3.
#[test]
fn two_joint_pair_with_estimated_acceleration_under_both_masters() {
    let mut scenario = section7();
    let pair = pair(&scenario);
    let mut late = |source, timing, coupling| {
        scenario.parameters.estimation.acceleration = source;
        let trace = run(&pair, &scenario, timing, coupling);
        assert!(
            trace.summary().max_torque_step <= 1.0,
            "{source:?}, {coupling:?}"
        );
        trace.max_error_after(3.0)
    };
    let jacobi = (AccelerationTiming::PreviousTorque, Coupling::Jacobi);
    let gauss_seidel = (AccelerationTiming::Current, Coupling::GaussSeidel);
    let means = late(AccelerationSource::StepMeans, jacobi.0, jacobi.1);
    let differentiated = late(AccelerationSource::Differentiator, jacobi.0, jacobi.1);
    let means_gs = late(
        AccelerationSource::StepMeans,
        gauss_seidel.0,
        gauss_seidel.1,
    );
    println!(
        "estimated acceleration, 2 joints, ||e|| on [3, 6] s: step means {means:e} (Jacobi), \
         {means_gs:e} (Gauss-Seidel); differentiator {differentiated:e} (Jacobi)"
    );
    assert!(means <= 5e-5, "Jacobi: {means:e}");
    assert!(means_gs <= 5e-4, "Gauss-Seidel: {means_gs:e}");
    assert!(
        means * 100.0 <= differentiated,
        "{means:e} against {differentiated:e}"
    );
}

/// The pair under a Jacobi master is the tool's own loop with the arm's
/// acceleration taken under the held torque: the same torques.
#[test]
fn the_pair_reproduces_the_in_process_loop() {
    let scenario = section7();
    let pair = pair(&scenario);
    let through_pair = jacobi(&pair, &scenario);
    let slave = pair.controller.instantiate("in-process", false).unwrap();
    let parameters = timed(&scenario.parameters, AccelerationTiming::PreviousTorque);
    let config = SimConfig {
        acceleration_timing: AccelerationTiming::PreviousTorque,
        ..scenario.config.clone()
    };
    let mut controller = finite_time_controller::fmu_controller::FmuController::new(
        &pair.controller,
        &slave,
        &parameters,
        &config.v0,
    )
    .unwrap();
    let in_process = simulate(
        &mut controller,
        scenario.arm.plant(),
        &scenario.trajectory,
        &config,
    )
    .unwrap();
    let difference = torque_difference(&through_pair, &in_process);
    println!("largest torque difference, pair against in-process: {difference:e} N m");
    assert!(difference <= 1e-9, "{difference:e} N m");
}

#[test]
fn seven_joint_pair_under_both_masters() {
    let arm = seven_link_arm();
    let (base, _) = parameters_for(&arm, 6.0);
    let reference = joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.1).collect();
    let config = config_for(7, q0, 6.0, Hold::ZeroOrder);
    let mut scenario = planar_scenario(arm, reference, config, base);
    let pair = pair(&scenario);
    let by_mu = jacobi(&pair, &scenario);
    let sequential = gauss_seidel(&pair, &scenario);
    scenario.parameters.jump_estimate = JumpEstimate::Identified;
    let identified = jacobi(&pair, &scenario);
    for (name, trace) in [
        ("Jacobi, jump_estimate = 0", &by_mu),
        ("Jacobi, jump_estimate = 1", &identified),
        ("Gauss-Seidel", &sequential),
    ] {
        let (late, step) = (trace.max_error_after(3.0), trace.summary().max_torque_step);
        println!("{name}, 7 joints: ||e|| on [3, 6] s {late:e}, largest torque step {step} N m");
        assert!(step <= 1.0, "{name}: largest torque step {step} N m");
    }
    assert!(by_mu.max_error_after(3.0) <= 5e-3);
    assert!(identified.max_error_after(3.0) <= 2e-4);
    assert!(sequential.max_error_after(3.0) <= 1e-4);
}

/// The identified response on the 2-DOF pair and the 3-link arm of the
/// examples under a Jacobi master.
#[test]
fn the_identified_response_under_a_jacobi_master() {
    for (file, bound) in [("two_link_sines.json", 2e-5), ("three_link.toml", 1e-4)] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/scenarios")
            .join(file);
        let mut scenario = Scenario::load(&path).unwrap();
        scenario.pair_hold = Hold::ZeroOrder;
        let pair = pair(&scenario);
        let inertia = jacobi(&pair, &scenario);
        scenario.parameters.jump_estimate = JumpEstimate::Identified;
        let identified = jacobi(&pair, &scenario);
        let (before, after) = (
            inertia.max_error_after(3.0),
            identified.max_error_after(3.0),
        );
        println!("{file}, Jacobi: ||e|| on [3, 6] s {before:e} with mu, {after:e} identified");
        assert!(after <= bound, "{file}: {after:e}");
        assert!(identified.summary().max_torque_step <= 1.0);
    }
}

fn connection(from: &str, to: &str) -> Connection {
    Connection {
        from: Port::parse(from).unwrap(),
        to: Port::parse(to).unwrap(),
    }
}

/// A system of the pair's two instances with `connections`, or the refusal.
fn build(pair: &Pair, connections: &[Connection], coupling: Coupling) -> Result<(), String> {
    let components = vec![
        Component {
            name: CONTROLLER.into(),
            slave: pair
                .controller
                .instantiate(CONTROLLER, false)
                .unwrap()
                .into(),
        },
        Component {
            name: ARM.into(),
            slave: pair.arm.instantiate(ARM, false).unwrap().into(),
        },
    ];
    System::new(components, connections, coupling)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

#[test]
fn connections_a_master_cannot_make_are_refused_with_their_names() {
    let scenario = section7();
    let pair = pair(&scenario);
    let refusal = |connections: &[Connection], coupling| {
        build(&pair, connections, coupling).expect_err(&format!("{connections:?}"))
    };
    let cases = [
        (
            vec![connection("robot.q[1]", "controller.q[1]")],
            "no component robot (the system has controller, arm)",
        ),
        (
            vec![connection("arm.q[9]", "controller.q[1]")],
            "component arm has no variable q[9]",
        ),
        (
            vec![connection("arm.v[1]", "controller.q[1]")],
            "arm.v[1] is not an output",
        ),
        (
            vec![connection("arm.q[1]", "controller.v[1]")],
            "controller.v[1] is not an input",
        ),
        (
            vec![
                connection("arm.q[1]", "controller.q[1]"),
                connection("arm.q[2]", "controller.q[1]"),
            ],
            "input controller.q[1] is fed twice: by arm.q[1] and by arm.q[2]",
        ),
    ];
    for (connections, expected) in cases {
        let message = refusal(&connections, Coupling::Jacobi);
        assert!(message.contains(expected), "{message}");
    }
    // The arm's acceleration depends directly on its torque: fed back into
    // its own torque, no order can step it.
    let feedback = [connection("arm.qddot[1]", "arm.v[1]")];
    let message = refusal(&feedback, Coupling::GaussSeidel);
    assert!(
        message
            .contains("a loop of direct feedthrough cannot be ordered: arm.qddot[1] -> arm.v[1]"),
        "{message}"
    );
    // A Jacobi master reads before it sets: the same connection is one step late, not a loop.
    assert!(build(&pair, &feedback, Coupling::Jacobi).is_ok());
}

/// fmpy validates the arm FMU, and loops written with fmpy give the Rust
/// master's torques: Jacobi and Gauss-Seidel order with the acceleration
/// measured, and Jacobi with it estimated from `qdot` (the step means).
#[test]
fn fmpy_couples_the_pair_as_the_rust_master_does() {
    let folder = tempfile::tempdir().unwrap();
    let packaged = package(2);
    for (order, source, bound) in [
        ("jacobi", AccelerationSource::Input, 2e-5),
        ("gauss-seidel", AccelerationSource::Input, 2e-5),
        ("jacobi", AccelerationSource::StepMeans, 5e-5),
    ] {
        let mut scenario = section7();
        scenario.parameters.estimation.acceleration = source;
        let arm_path = folder.path().join("ArmPlant.fmu");
        ftc_packaging::write_plant_fmu(&plant_package(&scenario), Path::new("."), &arm_path)
            .unwrap();
        let torques = folder.path().join("torques.csv");
        let code = ftc_fmu::parameters::get(
            &scenario.parameters,
            ftc_fmu::parameters::Field::AccelerationSource,
        )
        .to_string();
        let (ok, stdout, stderr) = python(
            "fmpy_pair.py",
            &[
                packaged.path.as_os_str(),
                arm_path.as_os_str(),
                torques.as_os_str(),
                "--order".as_ref(),
                order.as_ref(),
                "--acceleration-source".as_ref(),
                code.as_ref(),
            ],
        );
        println!("{stdout}");
        assert!(ok, "{stdout}\n{stderr}");
        assert!(
            stdout.contains("fmpy.validate_fmu (arm): no problems"),
            "{stdout}"
        );
        let late: f64 = stdout
            .lines()
            .find_map(|line| line.split("max ||e|| on [3, 6] s = ").nth(1))
            .expect("the figure")
            .trim()
            .parse()
            .unwrap();
        assert!(late <= bound, "{order}, {source:?}: {late:e}");
        let pair = pair(&scenario);
        let rust = if order == "jacobi" {
            jacobi(&pair, &scenario)
        } else {
            gauss_seidel(&pair, &scenario)
        };
        let rust_torques: Vec<&[f64]> = rust.samples.iter().map(|s| s.v()).collect();
        let difference = largest_difference(&torque_rows(&torques), &rust_torques);
        println!("{order}, {source:?}: largest torque difference, fmpy against the Rust master: {difference:e} N m");
        if source == AccelerationSource::Input {
            assert!(
                difference <= 1e-10,
                "{order}, {source:?}: {difference:e} N m"
            );
        } else {
            // The step means divide velocity differences by h, and the loop
            // carries the last-bit differences of fmpy's reference (computed
            // in Python) far: the torques part, the figures agree.
            let rust_late = rust.max_error_after(3.0);
            assert!(
                (late - rust_late).abs() <= 0.2 * rust_late,
                "{order}, {source:?}: fmpy {late:e}, Rust {rust_late:e}"
            );
        }
    }
}
