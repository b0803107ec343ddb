//! The arm FMU on its own: what it refuses and why, its direct feedthrough,
//! and its FMU state.

mod common;

use common::{assert_corrupted_state_refused, assert_refused, initialized, refusal};
use finite_time_controller::cosimulation::plant_package;
use finite_time_controller::scenario::Scenario;
use ftc_master::Fmu;
use std::path::Path;

fn arm_fmu(folder: &Path) -> Fmu {
    let scenario_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/two_link_sines.json");
    let scenario = Scenario::load(&scenario_path).unwrap();
    let path = folder.join("ArmPlant.fmu");
    ftc_packaging::write_plant_fmu(&plant_package(&scenario), Path::new("."), &path).unwrap();
    Fmu::load(&path).unwrap()
}

#[test]
fn bad_values_are_refused_with_the_variable_and_the_value() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = arm_fmu(folder.path());
    let slave = initialized(&fmu);
    let vr = |name: &str| fmu.value_reference(name).unwrap();
    assert_refused(vec![
        (
            slave.set_real(&[vr("q[1]")], &[0.0]),
            "q[1] is an output: it cannot be set",
        ),
        (
            slave.set_real(&[vr("v[2]")], &[f64::NAN]),
            "v[2] = NaN: expected a finite number",
        ),
        (
            slave.set_real(&[vr("q_start[1]")], &[0.1]),
            "q_start[1] is a fixed parameter: it can be set only before fmi2ExitInitializationMode",
        ),
        (
            slave.set_real(&[999], &[0.0]),
            "value reference 999 is not a variable of this FMU",
        ),
        (
            slave.get_boolean(&[vr("qddot[1]")], &mut [false]),
            "qddot[1] (value reference",
        ),
        (
            slave.do_step(0.5, 1e-3),
            "currentCommunicationPoint = 0.5: the FMU is at t = 0",
        ),
    ]);
    let fresh = fmu.instantiate("arm", false).unwrap();
    fresh.enter_initialization_mode().unwrap();
    let message = refusal(fresh.set_integer(&[vr("substeps")], &[0]));
    assert!(
        message.contains("substeps = 0: expected 1 to 10000"),
        "{message}"
    );
}

#[test]
fn the_acceleration_follows_the_torque_at_once() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = arm_fmu(folder.path());
    let slave = initialized(&fmu);
    let (v, qddot) = (
        fmu.value_references(&["v[1]", "v[2]"]).unwrap(),
        fmu.value_references(&["qddot[1]", "qddot[2]"]).unwrap(),
    );
    let mut before = [0.0; 2];
    slave.get_real(&qddot, &mut before).unwrap();
    slave.set_real(&v, &[10.0, 0.0]).unwrap();
    let mut after = [0.0; 2];
    slave.get_real(&qddot, &mut after).unwrap();
    assert!(after[0] > before[0] + 1.0, "{before:?} -> {after:?}");
    // The description says so, for masters that order their calls by it.
    let depends_on = fmu.direct_inputs_of(qddot[0]).unwrap();
    assert!(
        depends_on.contains(&v[0]) && depends_on.contains(&v[1]),
        "{depends_on:?}"
    );
    let q1 = fmu.value_reference("q[1]").unwrap();
    assert_eq!(fmu.direct_inputs_of(q1), Some(vec![]));
}

#[test]
fn a_diverging_step_is_refused_and_the_state_kept() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = arm_fmu(folder.path());
    let slave = initialized(&fmu);
    let q = fmu
        .value_references(&["q[1]", "q[2]", "qdot[1]", "qdot[2]"])
        .unwrap();
    let mut before = [0.0; 4];
    slave.get_real(&q, &mut before).unwrap();
    let v = fmu.value_reference("v[1]").unwrap();
    slave.set_real(&[v], &[1e308]).unwrap();
    let message = refusal(slave.do_step(0.0, 1e-3));
    assert!(
        message.contains("the arm's state is not finite after the step from t = 0"),
        "{message}"
    );
    let mut after = [0.0; 4];
    slave.get_real(&q, &mut after).unwrap();
    assert_eq!(before, after);
}

#[test]
fn a_restored_state_continues_bit_for_bit() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = arm_fmu(folder.path());
    let slave = initialized(&fmu);
    let v = fmu.value_references(&["v[1]", "v[2]"]).unwrap();
    let outputs = fmu
        .value_references(&["q[1]", "q[2]", "qdot[1]", "qdot[2]", "qddot[1]", "qddot[2]"])
        .unwrap();
    let run = |from: usize, steps: usize| {
        for k in from..from + steps {
            let t = k as f64 * 1e-3;
            slave
                .set_real(&v, &[5.0 * t.sin(), -3.0 * t.cos()])
                .unwrap();
            slave.do_step(t, 1e-3).unwrap();
        }
        let mut values = [0.0; 6];
        slave.get_real(&outputs, &mut values).unwrap();
        values
    };
    // Set once: the restored state must carry the ramp.
    slave
        .set_real_input_derivatives(&v, &[1, 1], &[2.0, -1.0])
        .unwrap();
    run(0, 500);
    let state = slave.get_state().unwrap();
    let bytes = slave.serialize_state(&state).unwrap();
    let first = run(500, 500);
    slave.set_state(&state).unwrap();
    assert_eq!(run(500, 500), first);
    let restored = slave.deserialize_state(&bytes).unwrap();
    slave.set_state(&restored).unwrap();
    assert_eq!(run(500, 500), first);
    assert_corrupted_state_refused(&slave, &bytes, 20);
}

#[test]
fn reading_the_acceleration_one_element_at_a_time_leaves_the_motion_alone() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = arm_fmu(folder.path());
    let (read, untouched) = (initialized(&fmu), initialized(&fmu));
    let v = fmu.value_references(&["v[1]", "v[2]"]).unwrap();
    let qddot = fmu.value_references(&["qddot[1]", "qddot[2]"]).unwrap();
    let state = fmu
        .value_references(&["q[1]", "q[2]", "qdot[1]", "qdot[2]"])
        .unwrap();
    let values = |slave: &ftc_master::Slave, references: &[u32]| {
        let mut values = vec![0.0; references.len()];
        slave.get_real(references, &mut values).unwrap();
        values
    };
    let mut snapshot = None;
    for k in 0..300 {
        let t = k as f64 * 1e-3;
        let torque = [5.0 * t.sin(), -3.0 * t.cos()];
        for slave in [&read, &untouched] {
            slave.set_real(&v, &torque).unwrap();
        }
        // As a Gauss-Seidel master reads it: after the torque, element by element.
        let one_by_one: Vec<f64> = qddot.iter().map(|&r| values(&read, &[r])[0]).collect();
        assert_eq!(one_by_one, values(&untouched, &qddot), "at t = {t}");
        if k == 100 {
            snapshot = Some((read.get_state().unwrap(), one_by_one));
        }
        for slave in [&read, &untouched] {
            slave.do_step(t, 1e-3).unwrap();
        }
        assert_eq!(
            values(&read, &state),
            values(&untouched, &state),
            "at t = {t}"
        );
    }
    // A restored state's acceleration is its own, not the last one read.
    let (earlier, at_earlier) = snapshot.unwrap();
    values(&read, &qddot);
    read.set_state(&earlier).unwrap();
    assert_eq!(values(&read, &qddot), at_earlier);
}

/// Under a first-order hold the master sets `v`'s derivative and the arm
/// ramps the torque over the step as the tool's own loop ramps it, bit for
/// bit; `v` then reads the torque the ramp reached.
#[test]
fn a_ramped_torque_moves_the_arm_along_its_line() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = arm_fmu(folder.path());
    let slave = initialized(&fmu);
    let v = fmu.value_references(&["v[1]", "v[2]"]).unwrap();
    let state = fmu
        .value_references(&["q[1]", "q[2]", "qdot[1]", "qdot[2]"])
        .unwrap();
    let (start, rate, h) = ([3.0, -2.0], [40.0, 25.0], 1e-3);
    slave.set_real(&v, &start).unwrap();
    slave
        .set_real_input_derivatives(&v, &[1, 1], &rate)
        .unwrap();
    let mut before = [0.0; 4];
    slave.get_real(&state, &mut before).unwrap();
    slave.do_step(0.0, h).unwrap();
    let mut after = [0.0; 4];
    slave.get_real(&state, &mut after).unwrap();

    let scenario_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/two_link_sines.json");
    let scenario = Scenario::load(&scenario_path).unwrap();
    let (mut q, mut qdot) = ([before[0], before[1]], [before[2], before[3]]);
    let substeps = scenario.config.substeps;
    ftc_sim::integrate(
        scenario.arm.plant(),
        0.0,
        h,
        substeps,
        &mut q,
        &mut qdot,
        &start,
        &rate,
        None,
    );
    assert_eq!(after, [q[0], q[1], qdot[0], qdot[1]]);
    let mut reached = [0.0; 2];
    slave.get_real(&v, &mut reached).unwrap();
    assert_eq!(reached, [start[0] + h * rate[0], start[1] + h * rate[1]]);

    let q1 = fmu.value_reference("q[1]").unwrap();
    assert_refused(vec![
        (
            slave.set_real_input_derivatives(&[v[0]], &[2], &[1.0]),
            "order = 2 for v[1]: only the first derivative is used",
        ),
        (
            slave.set_real_input_derivatives(&[q1], &[1], &[1.0]),
            "q[1] is not an input",
        ),
        (
            slave.set_real_input_derivatives(&[v[1]], &[1], &[f64::INFINITY]),
            "derivative of v[2] = inf: expected a finite number",
        ),
    ]);
}
