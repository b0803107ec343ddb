//! FMU state: rollback repeats steps bit for bit, a serialized state continues
//! identically in a fresh instance, and bad bytes or pointers are refused
//! without touching the instance.

mod common;

use ftc_fmi2::*;
use ftc_master::{Fmu, Slave};

fn started(fmu: &Fmu) -> Slave<'_> {
    let slave = fmu.instantiate("state", false).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    slave
}

/// Inputs of step `k`: a moving measurement so that every step differs.
fn step(fmu: &Fmu, slave: &Slave, k: usize) -> Vec<f64> {
    let t = k as f64 * 1e-3;
    let names = [
        "q[1]",
        "q[2]",
        "qdot[1]",
        "qdot[2]",
        "qddot[1]",
        "q_d[1]",
        "q_d_dot[2]",
    ];
    let references = fmu.value_references(&names).unwrap();
    let values: Vec<f64> = (0..names.len())
        .map(|i| 0.1 * (t * (i + 1) as f64).sin())
        .collect();
    slave.set_real(&references, &values).unwrap();
    slave.do_step(t, 1e-3).unwrap();
    outputs(fmu, slave)
}

fn outputs(fmu: &Fmu, slave: &Slave) -> Vec<f64> {
    let names = ["v[1]", "v[2]", "s[1]", "s[2]", "e_norm", "kappa"];
    let references = fmu.value_references(&names).unwrap();
    let mut values = vec![0.0; names.len()];
    slave.get_real(&references, &mut values).unwrap();
    let mut derivative = vec![0.0; 2];
    slave
        .get_real_output_derivatives(&references[..2], &[1, 1], &mut derivative)
        .unwrap();
    values.extend(derivative);
    values
}

#[test]
fn rolling_back_and_repeating_steps_is_bit_identical() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = started(&fmu);
    for k in 0..300 {
        step(&fmu, &slave, k);
    }
    let checkpoint = slave.get_state().unwrap();
    let first: Vec<Vec<f64>> = (300..600).map(|k| step(&fmu, &slave, k)).collect();
    for _ in 0..3 {
        slave.set_state(&checkpoint).unwrap();
        let again: Vec<Vec<f64>> = (300..600).map(|k| step(&fmu, &slave, k)).collect();
        assert_eq!(first, again);
    }
    // A state updated in place is the later one.
    let mut moving = slave.get_state().unwrap();
    step(&fmu, &slave, 600);
    let after_601 = outputs(&fmu, &slave);
    slave.update_state(&mut moving).unwrap();
    slave.set_state(&checkpoint).unwrap();
    slave.set_state(&moving).unwrap();
    assert_eq!(outputs(&fmu, &slave), after_601);
}

#[test]
fn a_serialized_state_continues_identically_in_a_fresh_instance() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let original = started(&fmu);
    for k in 0..250 {
        step(&fmu, &original, k);
    }
    let bytes = original
        .serialize_state(&original.get_state().unwrap())
        .unwrap();
    let expected: Vec<Vec<f64>> = (250..500).map(|k| step(&fmu, &original, k)).collect();

    let fresh = fmu.instantiate("fresh", false).unwrap();
    let restored = fresh.deserialize_state(&bytes).unwrap();
    fresh.set_state(&restored).unwrap();
    let continued: Vec<Vec<f64>> = (250..500).map(|k| step(&fmu, &fresh, k)).collect();
    assert_eq!(expected, continued);
}

#[test]
fn truncated_corrupted_and_foreign_bytes_are_refused() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = started(&fmu);
    for k in 0..20 {
        step(&fmu, &slave, k);
    }
    let bytes = slave.serialize_state(&slave.get_state().unwrap()).unwrap();
    let before = outputs(&fmu, &slave);
    let mut refusals = 0;
    for length in 0..bytes.len() {
        let error = slave
            .deserialize_state(&bytes[..length])
            .err()
            .expect("a truncated state is refused");
        assert_eq!(error.status, ftc_fmi2::Status::Error);
        refusals += 1;
    }
    for position in 0..bytes.len() {
        for flip in [0x01u8, 0x80] {
            let mut corrupted = bytes.clone();
            corrupted[position] ^= flip;
            let error = slave
                .deserialize_state(&corrupted)
                .err()
                .expect("a corrupted state is refused");
            assert!(
                error
                    .messages
                    .iter()
                    .any(|m| m.contains("serialized FMU state refused")),
                "{error}"
            );
            refusals += 1;
        }
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(slave.deserialize_state(&longer).is_err());
    assert!(slave
        .deserialize_state(b"not an FMU state at all, just some bytes")
        .is_err());
    assert_eq!(
        outputs(&fmu, &slave),
        before,
        "refusals leave the instance as it was"
    );
    step(&fmu, &slave, 20);
    println!(
        "{refusals} bad buffers refused ({} bytes per state)",
        bytes.len()
    );

    // A state of a 7-joint FMU is refused by a 2-joint instance.
    let seven = common::package(7);
    let fmu7 = Fmu::load(&seven.path).unwrap();
    let slave7 = started(&fmu7);
    let bytes7 = slave7
        .serialize_state(&slave7.get_state().unwrap())
        .unwrap();
    let error = slave
        .deserialize_state(&bytes7)
        .err()
        .expect("a state for 7 joints is refused");
    assert!(
        error.messages.iter().any(|m| m.contains("7 joints")),
        "{error}"
    );
}

#[test]
fn pointers_not_made_by_the_instance_are_refused() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let (a, b) = (started(&fmu), started(&fmu));
    let f = fmu.functions();
    unsafe {
        let mut of_a = std::ptr::null_mut();
        assert_eq!((f.get_fmu_state)(a.component(), &mut of_a), 0);
        assert_eq!(
            (f.set_fmu_state)(b.component(), of_a),
            3,
            "a state of another instance"
        );
        let mut on_stack = [0u8; 64];
        let foreign = on_stack.as_mut_ptr() as fmi2FMUstate;
        assert_eq!((f.set_fmu_state)(a.component(), foreign), 3);
        let mut size = 0;
        assert_eq!(
            (f.serialized_fmu_state_size)(a.component(), foreign, &mut size),
            3
        );
        let mut foreign_slot = foreign;
        assert_eq!((f.free_fmu_state)(a.component(), &mut foreign_slot), 3);
        assert_eq!((f.set_fmu_state)(a.component(), std::ptr::null_mut()), 3);
        let dangling = of_a;
        assert_eq!((f.free_fmu_state)(a.component(), &mut of_a), 0);
        assert!(of_a.is_null(), "freeing sets the pointer to NULL");
        assert_eq!(
            (f.set_fmu_state)(a.component(), dangling),
            3,
            "a freed state"
        );
    }
    assert!(a
        .log()
        .iter()
        .any(|r| r.message.contains("was not made by this instance")));
    assert!(b
        .log()
        .iter()
        .any(|r| r.message.contains("was not made by this instance")));
}

#[test]
fn a_state_of_another_format_version_is_refused_by_its_header() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = started(&fmu);
    let mut bytes = slave.serialize_state(&slave.get_state().unwrap()).unwrap();
    // Version 1 with a valid checksum: refused for its version, not its checksum.
    bytes[4..6].copy_from_slice(&1u16.to_le_bytes());
    let body = bytes.len() - 8;
    let sum = ftc_fmu::state::checksum_of(&bytes[..body]);
    bytes[body..].copy_from_slice(&sum);
    let error = slave
        .deserialize_state(&bytes)
        .err()
        .expect("an older format is refused");
    assert!(
        error
            .messages
            .iter()
            .any(|m| m.contains("format version 1, this FMU reads 8")),
        "{error}"
    );
}

/// A state asking for the packaged nominal model (inertia_estimate = 2) is
/// refused by an FMU packaged without one, and leaves it as it was.
#[test]
fn a_state_asking_for_a_packaged_model_the_fmu_lacks_is_refused() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = started(&fmu);
    step(&fmu, &slave, 0);
    let taken = slave.get_state().unwrap();
    let bytes = slave.serialize_state(&taken).unwrap();
    let mut snapshot = ftc_fmu::state::deserialize(&bytes).unwrap();
    snapshot.parameters.inertia_estimate = ftc_law::InertiaEstimate::Model;
    snapshot.parameters.estimation.nominal = ftc_law::NominalSource::Packaged;
    let error = slave
        .deserialize_state(&ftc_fmu::state::serialize(&snapshot))
        .err()
        .expect("refused when read");
    assert!(
        error
            .messages
            .iter()
            .any(|m| m.contains("inertia_estimate = 2 needs a nominal model packaged in the FMU")),
        "{error}"
    );
    let after_refusal = step(&fmu, &slave, 1);
    slave.set_state(&taken).unwrap();
    assert_eq!(after_refusal, step(&fmu, &slave, 1));
}
