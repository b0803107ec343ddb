//! Bad values and bad call sequences through the C ABI: each gets fmi2Error and
//! a logged message naming the variable and the value, and the instance keeps
//! its last good state.

mod common;

use common::initialized;

use ftc_fmi2::Status;
use ftc_master::{CallError, Fmu, Slave};

struct Fixture {
    _packaged: common::PackagedFmu,
    fmu: Fmu,
}

fn fixture() -> Fixture {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    Fixture {
        _packaged: packaged,
        fmu,
    }
}

fn vr(fmu: &Fmu, name: &str) -> u32 {
    fmu.value_reference(name).unwrap()
}

/// Inputs of a plausible step: q = (0.3, -0.4), the rest 0.
fn set_inputs(fmu: &Fmu, slave: &Slave) {
    slave
        .set_real(&[vr(fmu, "q[1]"), vr(fmu, "q[2]")], &[0.3, -0.4])
        .unwrap();
}

fn outputs(fmu: &Fmu, slave: &Slave) -> Vec<f64> {
    let names = [
        "v[1]", "v[2]", "e[1]", "e[2]", "s[1]", "s[2]", "e_norm", "kappa",
    ];
    let references: Vec<u32> = names.iter().map(|n| vr(fmu, n)).collect();
    let mut values = vec![0.0; names.len()];
    slave.get_real(&references, &mut values).unwrap();
    values
}

fn assert_refused(result: Result<Status, CallError>, expected: &[&str]) {
    let error = result.expect_err("the call should be refused");
    assert_eq!(error.status, Status::Error, "{error}");
    let message = error.messages.join(" | ");
    for part in expected {
        assert!(
            message.contains(part),
            "message {message:?} does not mention {part:?}"
        );
    }
}

/// A reference run: the same steps on an instance that saw no bad call.
fn reference_outputs(fmu: &Fmu, steps: usize) -> Vec<f64> {
    let slave = initialized(fmu);
    set_inputs(fmu, &slave);
    for k in 0..steps {
        slave.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    outputs(fmu, &slave)
}

/// After a refusal the instance gives the same outputs, and the same outputs
/// after further steps, as one that never saw the bad call.
fn assert_unharmed(fx: &Fixture, slave: &Slave, steps_done: usize) {
    assert_eq!(
        outputs(&fx.fmu, slave),
        reference_outputs(&fx.fmu, steps_done)
    );
    set_inputs(&fx.fmu, slave);
    slave.do_step(steps_done as f64 * 1e-3, 1e-3).unwrap();
    assert_eq!(
        outputs(&fx.fmu, slave),
        reference_outputs(&fx.fmu, steps_done + 1)
    );
}

#[test]
fn non_finite_inputs_are_refused() {
    let fx = fixture();
    let slave = initialized(&fx.fmu);
    set_inputs(&fx.fmu, &slave);
    slave.do_step(0.0, 1e-3).unwrap();
    for (name, value, shown) in [
        ("q[1]", f64::NAN, "NaN"),
        ("qdot[2]", f64::INFINITY, "inf"),
        ("q_d_dddot[1]", f64::NEG_INFINITY, "-inf"),
    ] {
        assert_refused(
            slave.set_real(&[vr(&fx.fmu, name)], &[value]),
            &[name, shown, "finite"],
        );
    }
    // All or nothing: a good value beside a bad one is not stored either.
    assert_refused(
        slave.set_real(
            &[vr(&fx.fmu, "q[2]"), vr(&fx.fmu, "q[1]")],
            &[5.0, f64::NAN],
        ),
        &["q[1] = NaN"],
    );
    assert_unharmed(&fx, &slave, 1);
}

#[test]
fn unknown_value_references_and_wrong_types_are_refused() {
    let fx = fixture();
    let slave = initialized(&fx.fmu);
    set_inputs(&fx.fmu, &slave);
    slave.do_step(0.0, 1e-3).unwrap();
    let count = fx.fmu.description().model_variables.variables.len() as u32;
    assert_refused(
        slave.set_real(&[count + 5], &[1.0]),
        &[&format!("value reference {}", count + 5), "not a variable"],
    );
    let mut value = [0.0];
    assert_refused(slave.get_real(&[u32::MAX], &mut value), &["4294967295"]);
    assert_refused(
        slave.set_real(&[vr(&fx.fmu, "a")], &[7.0]),
        &["a (value reference", "Integer"],
    );
    assert_refused(
        slave.set_integer(&[vr(&fx.fmu, "q[1]")], &[1]),
        &["q[1]", "Real"],
    );
    assert_refused(
        slave.set_boolean(&[vr(&fx.fmu, "q[1]")], &[true]),
        &["no Boolean variables"],
    );
    assert_refused(
        slave.set_real(&[vr(&fx.fmu, "v[1]")], &[1.0]),
        &["v[1] is an output"],
    );
    assert_refused(
        slave.set_real(&[vr(&fx.fmu, "mu")], &[1.0]),
        &["mu is a calculated parameter"],
    );
    assert_unharmed(&fx, &slave, 1);
}

#[test]
fn parameters_outside_their_rules_are_refused() {
    let fx = fixture();
    let slave = fx.fmu.instantiate("parameters", false).unwrap();
    slave.enter_initialization_mode().unwrap();
    assert_refused(
        slave.set_real(&[vr(&fx.fmu, "k1")], &[-1.0]),
        &["k1 = -1", "must be > 0"],
    );
    assert_refused(
        slave.set_integer(&[vr(&fx.fmu, "a")], &[8]),
        &["a = 8", "odd"],
    );
    assert_refused(
        slave.set_real(&[vr(&fx.fmu, "rho_model")], &[1.0]),
        &["rho_model = 1", "< 1"],
    );
    assert_refused(
        slave.set_integer(&[vr(&fx.fmu, "discretization")], &[4]),
        &["discretization = 4"],
    );
    let mut k1 = [0.0];
    slave.get_real(&[vr(&fx.fmu, "k1")], &mut k1).unwrap();
    assert_eq!(
        k1[0], 125.0,
        "a refused parameter keeps its last good value"
    );

    // Rules that tie parameters together are checked when initialization ends;
    // the instance stays in initialization mode for the master to correct them.
    slave.set_real(&[vr(&fx.fmu, "k1")], &[5000.0]).unwrap();
    assert_refused(
        slave.exit_initialization_mode(),
        &["k1 = 5000", "k2 * k3 > k1"],
    );
    slave.set_real(&[vr(&fx.fmu, "k1")], &[125.0]).unwrap();
    slave.exit_initialization_mode().unwrap();
    assert_refused(
        slave.set_real(&[vr(&fx.fmu, "k2")], &[10.0]),
        &["k2 is a fixed parameter"],
    );
}

#[test]
fn calls_out_of_sequence_are_refused() {
    let fx = fixture();
    let slave = fx.fmu.instantiate("sequence", false).unwrap();
    assert_refused(
        slave.do_step(0.0, 1e-3),
        &["fmi2DoStep", "Instantiated", "illegal call sequence"],
    );
    assert_refused(
        slave.exit_initialization_mode(),
        &["fmi2ExitInitializationMode", "Instantiated"],
    );
    let mut value = [0.0];
    assert_refused(
        slave.get_real(&[vr(&fx.fmu, "v[1]")], &mut value),
        &["fmi2GetReal", "Instantiated"],
    );
    slave.enter_initialization_mode().unwrap();
    assert_refused(
        slave.enter_initialization_mode(),
        &["fmi2EnterInitializationMode", "InitializationMode"],
    );
    assert_refused(
        slave.do_step(0.0, 1e-3),
        &["fmi2DoStep", "InitializationMode"],
    );
    slave.exit_initialization_mode().unwrap();
    assert_refused(
        slave.setup_experiment(1.0, None),
        &["fmi2SetupExperiment", "StepComplete"],
    );
    assert_refused(slave.cancel_step(), &["fmi2CancelStep"]);
    set_inputs(&fx.fmu, &slave);
    slave.do_step(0.0, 1e-3).unwrap();
    assert_unharmed(&fx, &slave, 1);
    slave.terminate().unwrap();
    assert_refused(slave.do_step(2e-3, 1e-3), &["fmi2DoStep", "Terminated"]);
    slave.reset().unwrap();
    slave.enter_initialization_mode().unwrap();
}

#[test]
fn zero_negative_and_misplaced_steps_are_refused() {
    let fx = fixture();
    let slave = initialized(&fx.fmu);
    set_inputs(&fx.fmu, &slave);
    slave.do_step(0.0, 1e-3).unwrap();
    assert_refused(
        slave.do_step(1e-3, 0.0),
        &["communicationStepSize = 0", "> 0"],
    );
    assert_refused(
        slave.do_step(1e-3, -1e-3),
        &["communicationStepSize = -0.001"],
    );
    assert_refused(
        slave.do_step(1e-3, f64::NAN),
        &["communicationStepSize = NaN"],
    );
    assert_refused(
        slave.do_step(0.5, 1e-3),
        &["currentCommunicationPoint = 0.5", "t = 0.001"],
    );
    assert_unharmed(&fx, &slave, 1);
}

#[test]
fn inputs_too_large_for_the_law_are_refused_at_the_step() {
    let fx = fixture();
    let slave = initialized(&fx.fmu);
    set_inputs(&fx.fmu, &slave);
    slave.do_step(0.0, 1e-3).unwrap();
    let qdot = vr(&fx.fmu, "qdot[1]");
    slave.set_real(&[qdot], &[1e300]).unwrap();
    assert_refused(slave.do_step(1e-3, 1e-3), &["not finite", "too large"]);
    slave.set_real(&[qdot], &[0.0]).unwrap();
    assert_unharmed(&fx, &slave, 1);
}

#[test]
fn instantiation_refuses_a_foreign_guid_model_exchange_and_a_tampered_description() {
    let fx = fixture();
    let functions = fx.fmu.functions();
    let resources = std::ffi::CString::new(fx.fmu.resource_uri()).unwrap();
    let name = c"x";
    let callbacks = ftc_fmi2::fmi2CallbackFunctions::default();
    let guid = std::ffi::CString::new(fx.fmu.guid()).unwrap();
    let instantiate = |fmu_type, guid: &std::ffi::CStr, resources: &std::ffi::CStr| unsafe {
        (functions.instantiate)(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            resources.as_ptr(),
            &callbacks,
            0,
            0,
        )
    };
    assert!(
        instantiate(0, &guid, &resources).is_null(),
        "model exchange is refused"
    );
    assert!(instantiate(1, c"{00000000-0000-0000-0000-000000000000}", &resources).is_null());
    assert!(instantiate(1, &guid, c"http://example.invalid/resources").is_null());
    let good = instantiate(1, &guid, &resources);
    assert!(!good.is_null());
    unsafe { (functions.free_instance)(good) };

    // Through the safe API the reason is logged.
    let description = fx
        .fmu
        .resource_uri()
        .replace("file://", "")
        .replace("/resources", "/modelDescription.xml");
    let text = std::fs::read_to_string(&description).unwrap();
    std::fs::write(
        &description,
        text.replace("lower bound of the eigenvalues", "lower bound"),
    )
    .unwrap();
    let error = fx
        .fmu
        .instantiate("tampered", false)
        .err()
        .expect("a tampered description is refused");
    assert!(
        error
            .messages
            .join(" ")
            .contains("another description for 2 joints"),
        "{error}"
    );
}

/// The torques read as one run (the per-step copy) and one by one agree, in
/// initialization mode (`v_start`) and after steps; a run that starts at `v[1]` but
/// goes on past `v[n]`, or holds an unknown reference, is read or refused as
/// its references are one by one.
#[test]
fn torques_read_as_a_run_or_one_by_one_agree() {
    let fx = fixture();
    let fmu = &fx.fmu;
    let slave = fmu.instantiate("under test", false).unwrap();
    let torques = [vr(fmu, "v[1]"), vr(fmu, "v[2]")];
    let read_run = |references: &[u32]| {
        let mut values = vec![0.0; references.len()];
        slave.get_real(references, &mut values).map(|_| values)
    };
    let read_each = |references: &[u32]| {
        references
            .iter()
            .map(|&r| read_run(&[r]).map(|values| values[0]))
            .collect::<Result<Vec<f64>, CallError>>()
    };
    slave
        .set_real(
            &[vr(fmu, "v_start[1]"), vr(fmu, "v_start[2]")],
            &[1.5, -2.5],
        )
        .unwrap();
    slave.setup_experiment(0.0, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    assert_eq!(read_run(&torques).unwrap(), [1.5, -2.5]);
    assert_eq!(read_each(&torques).unwrap(), [1.5, -2.5]);
    slave.exit_initialization_mode().unwrap();
    set_inputs(fmu, &slave);
    for k in 0..3 {
        slave.do_step(f64::from(k) * 1e-3, 1e-3).unwrap();
    }
    let after = read_run(&torques).unwrap();
    assert_ne!(after, [1.5, -2.5], "the torques moved");
    assert_eq!(after, read_each(&torques).unwrap());
    assert_eq!(read_run(&torques[1..]).unwrap(), [after[1]]);

    let past_the_end = [torques[0], torques[1], torques[1] + 1];
    match read_each(&past_the_end) {
        Ok(each) => assert_eq!(read_run(&past_the_end).unwrap(), each),
        Err(_) => assert!(read_run(&past_the_end).is_err()),
    }
    assert_refused(
        slave.get_real(&[torques[0], u32::MAX], &mut [0.0; 2]),
        &["value reference 4294967295"],
    );
}
