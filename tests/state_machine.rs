//! The FMI 2.0 co-simulation state table: every function, called through the C
//! ABI in every state, is accepted exactly where the standard allows it, and a
//! refused call leaves the state as it was. The table here is written from the
//! standard (FMI 2.0, section 4.2.4), independently of the FMU's own.

mod common;

use ftc_fmi2::*;
use ftc_fmu::state;
use ftc_fmu::MachineState;
use ftc_master::{Fmu, Slave};
use MachineState::*;

const STATES: [MachineState; 8] = MachineState::ALL;

/// (function, the states where the standard allows it). "step in progress" never
/// occurs: this FMU's fmi2DoStep is synchronous.
fn standard_table() -> Vec<(&'static str, Vec<MachineState>)> {
    let all_but_fatal = vec![
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ];
    let getters = vec![
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ];
    let setters = vec![Instantiated, InitializationMode, StepComplete];
    let status = vec![StepComplete, StepFailed, Terminated];
    vec![
        ("fmi2SetDebugLogging", all_but_fatal.clone()),
        ("fmi2SetupExperiment", vec![Instantiated]),
        ("fmi2EnterInitializationMode", vec![Instantiated]),
        ("fmi2ExitInitializationMode", vec![InitializationMode]),
        ("fmi2Terminate", vec![StepComplete, StepFailed]),
        ("fmi2Reset", all_but_fatal.clone()),
        ("fmi2GetReal", getters.clone()),
        ("fmi2GetInteger", getters.clone()),
        ("fmi2GetBoolean", getters.clone()),
        ("fmi2GetString", getters.clone()),
        ("fmi2SetReal", setters.clone()),
        ("fmi2SetInteger", setters.clone()),
        ("fmi2SetBoolean", setters.clone()),
        ("fmi2SetString", setters.clone()),
        ("fmi2GetFMUstate", all_but_fatal.clone()),
        ("fmi2SetFMUstate", all_but_fatal.clone()),
        ("fmi2FreeFMUstate", all_but_fatal.clone()),
        ("fmi2SerializedFMUstateSize", all_but_fatal.clone()),
        ("fmi2SerializeFMUstate", all_but_fatal.clone()),
        ("fmi2DeSerializeFMUstate", all_but_fatal),
        ("fmi2GetDirectionalDerivative", getters),
        ("fmi2SetRealInputDerivatives", setters),
        (
            "fmi2GetRealOutputDerivatives",
            vec![StepComplete, StepFailed, StepCanceled, Terminated, Error],
        ),
        ("fmi2DoStep", vec![StepComplete]),
        ("fmi2CancelStep", vec![]),
        ("fmi2GetStatus", status.clone()),
        ("fmi2GetRealStatus", status.clone()),
        ("fmi2GetIntegerStatus", status.clone()),
        ("fmi2GetBooleanStatus", status.clone()),
        ("fmi2GetStringStatus", status),
    ]
}

/// Serialized FMU states of a real instance: one before initialization and one
/// after a step, to be relabelled with any state.
struct Templates {
    before: Vec<u8>,
    after: Vec<u8>,
}

fn templates(fmu: &Fmu) -> Templates {
    let slave = fmu.instantiate("template", false).unwrap();
    let before = slave.serialize_state(&slave.get_state().unwrap()).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    slave.do_step(0.0, 1e-3).unwrap();
    let after = slave.serialize_state(&slave.get_state().unwrap()).unwrap();
    Templates { before, after }
}

/// Puts `slave` into `machine` by restoring a relabelled FMU state.
fn enter(slave: &Slave, templates: &Templates, machine: MachineState) {
    let template = if matches!(machine, Instantiated | InitializationMode) {
        &templates.before
    } else {
        &templates.after
    };
    let mut snapshot = state::deserialize(template).unwrap();
    snapshot.machine = machine;
    let restored = slave
        .deserialize_state(&state::serialize(&snapshot))
        .unwrap();
    slave.set_state(&restored).unwrap();
}

fn machine_of(slave: &Slave) -> MachineState {
    let taken = slave
        .get_state()
        .expect("the state can be read outside Fatal");
    state::deserialize(&slave.serialize_state(&taken).unwrap())
        .unwrap()
        .machine
}

/// Calls `function` with arguments that are valid in the states that allow it.
fn call(fmu: &Fmu, slave: &Slave, templates: &Templates, function: &str) -> fmi2Status {
    let f = fmu.functions();
    let c = slave.component();
    let q1 = fmu.value_reference("q[1]").unwrap();
    let v1 = fmu.value_reference("v[1]").unwrap();
    let a = fmu.value_reference("a").unwrap();
    let (mut real, mut integer, mut boolean, mut text) = (0.0, 0, 0, std::ptr::null());
    let mut status_value = 0;
    let mut size = 0usize;
    let order = 1;
    let null_vr: *const u32 = std::ptr::null();
    unsafe {
        match function {
            "fmi2SetDebugLogging" => (f.set_debug_logging)(c, 0, 0, std::ptr::null()),
            "fmi2SetupExperiment" => (f.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode" => (f.enter_initialization_mode)(c),
            "fmi2ExitInitializationMode" => (f.exit_initialization_mode)(c),
            "fmi2Terminate" => (f.terminate)(c),
            "fmi2Reset" => (f.reset)(c),
            "fmi2GetReal" => (f.get_real)(c, &q1, 1, &mut real),
            "fmi2GetInteger" => (f.get_integer)(c, &a, 1, &mut integer),
            "fmi2GetBoolean" => (f.get_boolean)(c, null_vr, 0, &mut boolean),
            "fmi2GetString" => (f.get_string)(c, null_vr, 0, &mut text),
            "fmi2SetReal" => (f.set_real)(c, &q1, 1, &0.1),
            "fmi2SetInteger" => (f.set_integer)(c, null_vr, 0, std::ptr::null()),
            "fmi2SetBoolean" => (f.set_boolean)(c, null_vr, 0, std::ptr::null()),
            "fmi2SetString" => (f.set_string)(c, null_vr, 0, std::ptr::null()),
            "fmi2GetFMUstate" => {
                let mut s = std::ptr::null_mut();
                let status = (f.get_fmu_state)(c, &mut s);
                (f.free_fmu_state)(c, &mut s);
                status
            }
            "fmi2FreeFMUstate" => (f.free_fmu_state)(c, &mut std::ptr::null_mut()),
            "fmi2SetFMUstate" | "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate" => {
                // A state of this very instance (NULL where taking one is refused).
                let mut s = std::ptr::null_mut();
                let _ = (f.get_fmu_state)(c, &mut s);
                let status = match function {
                    "fmi2SetFMUstate" => (f.set_fmu_state)(c, s),
                    "fmi2SerializedFMUstateSize" => (f.serialized_fmu_state_size)(c, s, &mut size),
                    _ => {
                        let mut bytes = vec![0; 100_000];
                        (f.serialize_fmu_state)(c, s, bytes.as_mut_ptr(), bytes.len())
                    }
                };
                let _ = (f.free_fmu_state)(c, &mut s);
                status
            }
            "fmi2DeSerializeFMUstate" => {
                let bytes = &templates.after;
                let mut s = std::ptr::null_mut();
                let status = (f.deserialize_fmu_state)(
                    c,
                    bytes.as_ptr() as *const fmi2Byte,
                    bytes.len(),
                    &mut s,
                );
                let _ = (f.free_fmu_state)(c, &mut s);
                status
            }
            "fmi2GetDirectionalDerivative" => {
                (f.get_directional_derivative)(c, &v1, 1, &q1, 1, &1.0, &mut real)
            }
            "fmi2SetRealInputDerivatives" => {
                (f.set_real_input_derivatives)(c, &q1, 1, &order, &0.0)
            }
            "fmi2GetRealOutputDerivatives" => {
                (f.get_real_output_derivatives)(c, &v1, 1, &order, &mut real)
            }
            "fmi2DoStep" => (f.do_step)(c, 1e-3, 1e-3, FMI2_TRUE),
            "fmi2CancelStep" => (f.cancel_step)(c),
            "fmi2GetStatus" => (f.get_status)(c, 0, &mut status_value),
            "fmi2GetRealStatus" => (f.get_real_status)(c, 2, &mut real),
            "fmi2GetIntegerStatus" => (f.get_integer_status)(c, 0, &mut integer),
            "fmi2GetBooleanStatus" => (f.get_boolean_status)(c, 3, &mut boolean),
            "fmi2GetStringStatus" => (f.get_string_status)(c, 1, &mut text),
            other => panic!("no call for {other}"),
        }
    }
}

#[test]
fn every_function_in_every_state() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let templates = templates(&fmu);
    let table = standard_table();
    assert_eq!(
        table.len(),
        30,
        "every state-governed function of the co-simulation API"
    );
    let mut checked = 0;
    for (function, allowed) in &table {
        for machine in STATES {
            let slave = fmu.instantiate("probe", false).unwrap();
            enter(&slave, &templates, machine);
            let logged_before = slave.log().len();
            let status = call(&fmu, &slave, &templates, function);
            let messages: Vec<String> = slave.log()[logged_before..]
                .iter()
                .map(|r| r.message.clone())
                .collect();
            let refused_for_sequence = messages.iter().any(|m| m.contains("illegal call sequence"));
            if allowed.contains(&machine) {
                assert!(
                    !refused_for_sequence,
                    "{function} in {machine:?} must be allowed: {messages:?}"
                );
                // What an allowed call answers: fmi2OK, but where the FMU
                // provides nothing or ignores what it is handed.
                let expected = match *function {
                    "fmi2GetDirectionalDerivative" => 3,
                    "fmi2SetRealInputDerivatives" => 1,
                    "fmi2GetIntegerStatus" | "fmi2GetStringStatus" => 2,
                    _ => 0,
                };
                assert_eq!(status, expected, "{function} in {machine:?}: {messages:?}");
            } else {
                assert_eq!(status, 3, "{function} in {machine:?} must return fmi2Error");
                assert!(
                    messages
                        .iter()
                        .any(|m| m
                            .starts_with(&format!("{function}: not allowed in state {machine:?}"))),
                    "{function} in {machine:?}: {messages:?}"
                );
                if machine != Fatal {
                    assert_eq!(
                        machine_of(&slave),
                        machine,
                        "a refused {function} changed the state"
                    );
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 30 * 8);
}

#[test]
fn transitions_of_the_standard() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = fmu.instantiate("transitions", false).unwrap();
    assert_eq!(machine_of(&slave), Instantiated);
    slave.enter_initialization_mode().unwrap();
    assert_eq!(machine_of(&slave), InitializationMode);
    slave.exit_initialization_mode().unwrap();
    assert_eq!(machine_of(&slave), StepComplete);
    slave.do_step(0.0, 1e-3).unwrap();
    assert_eq!(machine_of(&slave), StepComplete);
    slave.terminate().unwrap();
    assert_eq!(machine_of(&slave), Terminated);
    slave.reset().unwrap();
    assert_eq!(machine_of(&slave), Instantiated);
}

#[test]
fn reset_gives_a_clean_instance_from_every_state() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let templates = templates(&fmu);
    let fresh = fmu.instantiate("fresh", false).unwrap();
    let clean =
        state::deserialize(&fresh.serialize_state(&fresh.get_state().unwrap()).unwrap()).unwrap();
    for machine in STATES.into_iter().filter(|m| *m != Fatal) {
        let slave = fmu.instantiate("reset", false).unwrap();
        enter(&slave, &templates, machine);
        let k1 = fmu.value_reference("k1").unwrap();
        if machine == Instantiated {
            slave.set_real(&[k1], &[99.0]).unwrap();
        }
        slave.reset().unwrap();
        let after =
            state::deserialize(&slave.serialize_state(&slave.get_state().unwrap()).unwrap())
                .unwrap();
        assert_eq!(
            after, clean,
            "fmi2Reset from {machine:?} does not give the instantiated state"
        );
    }
}

#[test]
fn free_instance_from_every_state() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let templates = templates(&fmu);
    for machine in STATES {
        let slave = fmu.instantiate("free", false).unwrap();
        enter(&slave, &templates, machine);
        // Left over FMU states are freed with the instance.
        let _ = slave.get_state().map(std::mem::forget);
        drop(slave);
    }
    unsafe { (fmu.functions().free_instance)(std::ptr::null_mut()) };
}
