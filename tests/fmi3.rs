//! The FMI 3.0 FMU: fmpy validates and co-simulates it; the Rust master runs
//! it beside the FMI 2.0 FMU with the same torques bit for bit; its state
//! table, written here from the FMI 3.0 standard (co-simulation without Event
//! Mode), holds through the C ABI in every state; its refusals name what they
//! refuse; a master that sets `n` in Configuration Mode gets an FMU of that size.

mod common;

use common::{package, planar_scenario, seven_link_arm};
use finite_time_controller::compare::{law_run, through_fmu, through_fmu3};
use finite_time_controller::cosimulation::{
    controller_fmu_for, plant_package, through_pair, FmiVersion,
};
use finite_time_controller::scenario::{Master, Scenario};
use ftc_fmi3::*;
use ftc_fmi3_export::{MachineState, Snapshots};
use ftc_fmu::abi3::*;
use ftc_fmu::fmi3::{
    description::instantiation_token, fmi2_state, value_reference, Instance3, DOF_REFERENCE,
};
use ftc_master::fmi3::Fmu3;
use ftc_master::Fmu;
use ftc_sim::reference::Reference;
use std::cell::RefCell;
use std::ffi::{c_void, CStr, CString};
use MachineState::*;

struct Packaged3 {
    _folder: tempfile::TempDir,
    path: std::path::PathBuf,
}

fn package3() -> Packaged3 {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("FiniteTimeController3.fmu");
    ftc_packaging::write_file(&path, &ftc_packaging::controller_fmu3().unwrap()).unwrap();
    Packaged3 {
        _folder: folder,
        path,
    }
}

#[test]
fn fmpy_validates_and_cosimulates_the_fmi3_fmu_like_the_fmi2_fmu() {
    let three = package3();
    let (two, seven) = (package(2), package(7));
    let chain = common::robots::panda_chain(1.1)
        .expect("the Panda's URDF: pip install -r tests/python/requirements.txt");
    let panda = three.path.with_file_name("Panda3.fmu");
    let bytes = ftc_packaging::controller_fmu3_with_model(&chain, std::path::Path::new(""));
    ftc_packaging::write_file(&panda, &bytes.unwrap()).unwrap();
    let (ok, stdout, stderr) = common::python(
        "fmpy_fmi3.py",
        &[
            three.path.as_os_str(),
            two.path.as_os_str(),
            seven.path.as_os_str(),
            panda.as_os_str(),
        ],
    );
    println!("{stdout}");
    assert!(ok, "the fmpy FMI 3.0 run failed:\n{stdout}\n{stderr}");
    for line in [
        "fmpy.validate_fmu (FMI 3.0): no problems",
        "fmutool -check (fmu-manipulation-toolbox): compliant with FMI 3.0",
        "6001 torques equal to the FMI 2.0 FMU's bit for bit",
        "2000 steps of torques and rates equal to the 7-joint FMI 2.0 FMU's bit for bit",
        "packaged nominal model (FMI 3.0): validation clean; n = 7, fixed",
        "fmpy FMI 3.0: ok",
    ] {
        assert!(stdout.contains(line), "{line} missing from:\n{stdout}");
    }
}

/// OMSimulator reads each FMI 3.0 array as one value (its fmi3GetFloat64
/// asks one value of each array variable), which the FMU refuses with what
/// is wrong rather than hand out part of an array; OMSimulator goes on and
/// ends the run normally. So the manual sends OMSimulator's users to the
/// FMI 2.0 FMU; this test notices when a build of OMSimulator reads arrays.
#[test]
fn omsimulator_reads_arrays_as_scalars_and_the_fmu_says_so() {
    let three = package3();
    let (ok, stdout, stderr) = common::python("omsimulator_fmi3.py", &[three.path.as_os_str()]);
    let log = format!("{stdout}{stderr}");
    println!("{log}");
    assert!(ok, "{log}");
    assert!(
        log.contains(
            "fmi3GetFloat64: nValues = 1: the 1 value references name 2 values (2 joints)"
        ),
        "{log}"
    );
    for call in ["instantiate", "initialize", "terminate", "delete"] {
        assert!(log.contains(&format!("{call}: ok")), "{call}: {log}");
    }
}

/// A folder with the 2-joint FMI 3.0 FMU of scalars in it, the open-loop
/// signal of `tests/data`, the FMU's path, and the 2-joint FMI 2.0 FMU.
fn scalars_beside_fmi2() -> (
    tempfile::TempDir,
    std::path::PathBuf,
    std::path::PathBuf,
    common::PackagedFmu,
) {
    let folder = tempfile::tempdir().unwrap();
    let signal =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/open_loop_2dof.csv");
    let scalars = folder.path().join("FiniteTimeController3_scalars_2dof.fmu");
    let bytes = ftc_packaging::controller_fmu3_scalars(2).unwrap();
    ftc_packaging::write_file(&scalars, &bytes).unwrap();
    (folder, signal, scalars, package(2))
}

/// The FMI 3.0 FMU of scalars (`package --fmi 3 --scalars 2`) in
/// OMSimulator's C API, driven by the open-loop signal of `tests/data`: every
/// call ok, nothing but information logged, the torques those of the FMI 2.0
/// FMU in OMSimulator bit for bit, and the Rust master's to 1e-13 (its time
/// grid adds its steps).
#[test]
fn omsimulator_runs_the_fmi3_fmu_of_scalars_as_the_fmi2_fmu() {
    let (folder, signal, scalars, two) = scalars_beside_fmi2();
    let mut runs = Vec::new();
    for fmu in [&scalars, &two.path] {
        let torques = folder.path().join("torques.csv");
        let (ok, stdout, stderr) = common::python(
            "omsimulator_open_loop.py",
            &[fmu.as_os_str(), signal.as_os_str(), torques.as_os_str()],
        );
        let log = format!("{stdout}{stderr}");
        println!("{log}");
        assert!(ok, "{log}");
        for line in log.lines() {
            assert!(
                !line.contains("error") && !line.contains("warning"),
                "OMSimulator logged: {line}"
            );
        }
        runs.push(common::torque_rows(&torques));
    }
    let rust = common::open_loop_torques(&Fmu::load(&two.path).unwrap(), &signal);
    assert!(
        runs[0] == runs[1],
        "FMI 3.0 against FMI 2.0 in OMSimulator: not the same torques"
    );
    let difference = common::largest_difference(&runs[1], &rust);
    println!("OMSimulator against the Rust master: {difference:e} N m");
    assert!(
        difference <= 1e-13,
        "OMSimulator against the Rust master: {difference:e} N m"
    );
}

fn torques(trace: &ftc_sim::Trace) -> Vec<Vec<f64>> {
    trace.samples.iter().map(|s| s.v().to_vec()).collect()
}

/// The scenario through both versions, under `master`: the same torques bit
/// for bit, and the law's figures.
fn both_versions(scenario: &Scenario) -> ftc_sim::Trace {
    let folder = tempfile::tempdir().unwrap();
    let fmi2 = package(scenario.dof());
    let fmi2 = Fmu::load(&fmi2.path).unwrap();
    let fmi3 = package3();
    let fmi3 = Fmu3::load(&fmi3.path).unwrap();
    let (two, three) = match scenario.master.coupling() {
        None => (
            through_fmu(&fmi2, scenario, &scenario.parameters, &mut |_| {}).unwrap(),
            through_fmu3(&fmi3, scenario, &scenario.parameters, &mut |_| {}).unwrap(),
        ),
        Some(coupling) => {
            let arm_path = folder.path().join("arm.fmu");
            ftc_packaging::write_plant_fmu(&plant_package(scenario), folder.path(), &arm_path)
                .unwrap();
            let arm = Fmu::load(&arm_path).unwrap();
            let parameters = &scenario.parameters;
            let run = |fmu: finite_time_controller::cosimulation::ControllerFmu| {
                through_pair(fmu, &arm, scenario, parameters, coupling, &mut |_| {}).unwrap()
            };
            (run((&fmi2).into()), run((&fmi3).into()))
        }
    };
    assert_eq!(
        torques(&two),
        torques(&three),
        "{}: the FMI 3.0 FMU's torques differ from the FMI 2.0 FMU's",
        scenario.name
    );
    three
}

#[test]
fn the_rust_master_gets_the_fmi2_torques_bit_for_bit_for_2_and_7_joints() {
    let section7 = planar_scenario(
        ftc_sim::plant::PlanarArm::section7(),
        ftc_sim::reference::Sinusoids::section7(),
        ftc_sim::SimConfig::section7(ftc_sim::Hold::ZeroOrder),
        common::section7_parameters(ftc_law::Discretization::Implicit),
    );
    let arm = seven_link_arm();
    let (parameters, _) = common::parameters_for(&arm, 6.0);
    let reference = common::joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.1).collect();
    let seven = planar_scenario(
        arm,
        reference,
        common::config_for(7, q0, 6.0, ftc_sim::Hold::ZeroOrder),
        parameters,
    );
    for (scenario, master, bound) in [
        (&section7, Master::Jacobi, 1e-4),
        (&section7, Master::InProcess, 1e-4),
        (&section7, Master::GaussSeidel, 1e-4),
        (&seven, Master::Jacobi, 5e-3),
        (&seven, Master::InProcess, 1e-4),
    ] {
        let scenario = Scenario {
            master,
            ..scenario.clone()
        };
        let trace = both_versions(&scenario);
        let late = trace.max_error_after(scenario.config.duration / 2.0);
        println!(
            "{} joints, {master:?}: FMI 3.0 torques = FMI 2.0 torques over {} samples; ||e|| over the second half {late:.2e}",
            scenario.dof(),
            trace.samples.len()
        );
        assert!(late < bound, "{late}");
    }
}

/// The Panda scenario of examples/urdf: the nominal model packaged in the
/// controller FMU, both versions of it beside the arm FMU from the URDF
/// under the Jacobi master.
#[test]
fn the_panda_with_its_nominal_model_packaged_runs_alike_in_both_versions() {
    let folder = tempfile::tempdir().unwrap();
    let printed = std::process::Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/urdf/scenario.py"
        ))
        .arg("panda")
        .output()
        .unwrap();
    assert!(
        printed.status.success(),
        "examples/urdf/scenario.py: {}",
        String::from_utf8_lossy(&printed.stderr)
    );
    let path = folder.path().join("panda.toml");
    std::fs::write(&path, &printed.stdout).unwrap();
    let scenario = Scenario::load(&path).unwrap();
    let write = |name: &str, bytes: Vec<u8>| {
        let path = folder.path().join(name);
        ftc_packaging::write_file(&path, &bytes).unwrap();
        path
    };
    let fmi2 = write(
        "two.fmu",
        controller_fmu_for(&scenario, FmiVersion::Two).unwrap(),
    );
    let fmi3 = write(
        "three.fmu",
        controller_fmu_for(&scenario, FmiVersion::Three).unwrap(),
    );
    let arm_path = folder.path().join("arm.fmu");
    ftc_packaging::write_plant_fmu(&plant_package(&scenario), folder.path(), &arm_path).unwrap();
    let (fmi2, fmi3, arm) = (
        Fmu::load(&fmi2).unwrap(),
        Fmu3::load(&fmi3).unwrap(),
        Fmu::load(&arm_path).unwrap(),
    );
    let run = |fmu: finite_time_controller::cosimulation::ControllerFmu| {
        law_run(
            fmu,
            Some(&arm),
            &scenario,
            &scenario.parameters,
            &mut |_| {},
        )
        .unwrap()
    };
    let (two, three) = (run((&fmi2).into()), run((&fmi3).into()));
    assert_eq!(torques(&two), torques(&three));
    let late = three.max_error_after(3.0);
    println!("Panda, nominal model packaged, Jacobi: FMI 3.0 torques = FMI 2.0 torques; ||e|| on [3, 6] s {late:.2e}");
    // The figure docs/manual.md quotes.
    common::assert_within(
        late,
        3.48e-6,
        1.5,
        "Panda, FMI 3.0, Jacobi: max ||e|| on [3, 6] s",
    );

    // Its n is the model's: another is refused, naming both.
    let slave = fmi3.instantiate("fixed n", false).unwrap();
    slave.enter_configuration_mode().unwrap();
    let n = fmi3.value_reference("n").unwrap();
    let refused = slave.set_uint64(&[n], &[3]).unwrap_err().to_string();
    assert!(
        refused.contains("n = 3") && refused.contains("nominal model of 7 joints"),
        "{refused}"
    );
    slave.set_uint64(&[n], &[7]).unwrap();
}

/// An instance made through the C ABI, with what it logs.
struct Instance {
    pointer: fmi3Instance,
    log: Box<RefCell<Vec<String>>>,
}

unsafe extern "C" fn record(
    environment: fmi3InstanceEnvironment,
    _status: fmi3Status,
    _category: fmi3String,
    message: fmi3String,
) {
    let log = unsafe { &*(environment as *const RefCell<Vec<String>>) };
    log.borrow_mut()
        .push(unsafe { CStr::from_ptr(message) }.to_string_lossy().into());
}

impl Instance {
    /// An instance for `token`, or what the refusal logged.
    fn instantiate(token: &str, event_mode: bool) -> Result<Instance, Vec<String>> {
        let log = Box::new(RefCell::new(Vec::new()));
        let token = CString::new(token).unwrap();
        let environment = &*log as *const RefCell<Vec<String>> as *mut c_void;
        let pointer = unsafe {
            common::fmi3_calls::instantiate(&token, event_mode, environment, Some(record))
        };
        if pointer.is_null() {
            return Err(log.take());
        }
        Ok(Instance { pointer, log })
    }

    fn new() -> Instance {
        Instance::instantiate(instantiation_token(), false).unwrap()
    }

    fn last(&self) -> String {
        self.log.borrow().last().cloned().unwrap_or_default()
    }

    fn vr(name: &str) -> u32 {
        value_reference(name).unwrap_or_else(|| panic!("no variable {name}"))
    }

    fn set_n(&self, n: u64) -> fmi3Status {
        unsafe { fmi3SetUInt64(self.pointer, &DOF_REFERENCE, 1, &n, 1) }
    }

    fn get_float64(&self, name: &str, values: &mut [f64]) -> fmi3Status {
        let vr = Instance::vr(name);
        unsafe { fmi3GetFloat64(self.pointer, &vr, 1, values.as_mut_ptr(), values.len()) }
    }

    fn set_float64(&self, name: &str, values: &[f64]) -> fmi3Status {
        let vr = Instance::vr(name);
        unsafe { fmi3SetFloat64(self.pointer, &vr, 1, values.as_ptr(), values.len()) }
    }

    fn initialize(&self) {
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(self.pointer, false, 0.0, 0.0, false, 0.0),
                0
            );
            assert_eq!(fmi3ExitInitializationMode(self.pointer), 0);
        }
    }

    fn do_step(&self, t: f64) -> fmi3Status {
        unsafe { common::fmi3_calls::do_step(fmi3DoStep, self.pointer, t, 1e-3) }
    }

    fn serialized(&self) -> Vec<u8> {
        let mut state: fmi3FMUState = std::ptr::null_mut();
        let mut size = 0;
        unsafe {
            assert_eq!(fmi3GetFMUState(self.pointer, &mut state), 0);
            assert_eq!(
                fmi3SerializedFMUStateSize(self.pointer, state, &mut size),
                0
            );
            let mut bytes = vec![0u8; size];
            assert_eq!(
                fmi3SerializeFMUState(self.pointer, state, bytes.as_mut_ptr(), size),
                0
            );
            assert_eq!(fmi3FreeFMUState(self.pointer, &mut state), 0);
            bytes
        }
    }

    /// Restores serialized `bytes`; the status.
    fn restore(&self, bytes: &[u8]) -> fmi3Status {
        let mut state: fmi3FMUState = std::ptr::null_mut();
        unsafe {
            let status =
                fmi3DeserializeFMUState(self.pointer, bytes.as_ptr(), bytes.len(), &mut state);
            if status != 0 {
                return status;
            }
            let status = fmi3SetFMUState(self.pointer, state);
            fmi3FreeFMUState(self.pointer, &mut state);
            status
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.pointer) };
    }
}

/// A fresh instance in `state`: by the calls that lead there, or for the
/// error state by restoring a stepped instance's state relabelled.
fn in_state(state: MachineState) -> Instance {
    let instance = Instance::new();
    match state {
        Instantiated => {}
        ConfigurationMode => assert_eq!(unsafe { fmi3EnterConfigurationMode(instance.pointer) }, 0),
        InitializationMode => assert_eq!(
            unsafe { fmi3EnterInitializationMode(instance.pointer, false, 0.0, 0.0, false, 0.0) },
            0
        ),
        StepMode | Terminated | Error => {
            instance.initialize();
            assert_eq!(instance.do_step(0.0), 0);
            if state == Terminated {
                assert_eq!(unsafe { fmi3Terminate(instance.pointer) }, 0);
            }
            if state == Error {
                let mut snapshot = Instance3::deserialize(&instance.serialized()).unwrap();
                snapshot.state = Error;
                snapshot.instance.machine = fmi2_state(Error);
                assert_eq!(instance.restore(&Instance3::serialize(&snapshot)), 0);
            }
        }
        Fatal => unreachable!("no call leads to Fatal"),
    }
    instance
}

/// Calls `function` on `instance`, in `state`, with arguments valid where it is allowed.
fn call(instance: &Instance, state: MachineState, function: &str) -> fmi3Status {
    let c = instance.pointer;
    let mut v = [0.0; 2];
    let mut n = [0u64];
    let v_reference = Instance::vr("v");
    unsafe {
        match function {
            "fmi3SetDebugLogging" => fmi3SetDebugLogging(c, true, 0, std::ptr::null()),
            "fmi3EnterConfigurationMode" => fmi3EnterConfigurationMode(c),
            "fmi3ExitConfigurationMode" => fmi3ExitConfigurationMode(c),
            "fmi3EnterInitializationMode" => {
                fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0)
            }
            "fmi3ExitInitializationMode" => fmi3ExitInitializationMode(c),
            "fmi3EnterEventMode" => fmi3EnterEventMode(c),
            "fmi3EnterStepMode" => fmi3EnterStepMode(c),
            "fmi3Terminate" => fmi3Terminate(c),
            "fmi3Reset" => fmi3Reset(c),
            "fmi3GetUInt64" => fmi3GetUInt64(c, &DOF_REFERENCE, 1, n.as_mut_ptr(), 1),
            "fmi3GetFloat64" => instance.get_float64("v", &mut v),
            "fmi3SetFloat64" => instance.set_float64("q", &[0.1, 0.2]),
            "fmi3SetUInt64" => instance.set_n(2),
            "fmi3GetFMUState" => {
                let mut state: fmi3FMUState = std::ptr::null_mut();
                let status = fmi3GetFMUState(c, &mut state);
                if status == 0 {
                    assert_eq!(fmi3FreeFMUState(c, &mut state), 0);
                }
                status
            }
            "fmi3GetOutputDerivatives" => {
                fmi3GetOutputDerivatives(c, &v_reference, 1, &1, v.as_mut_ptr(), 2)
            }
            "fmi3DoStep" => {
                // An instance stepped once is at 1 ms.
                let stepped = matches!(state, StepMode | Terminated | Error);
                instance.do_step(if stepped { 1e-3 } else { 0.0 })
            }
            "fmi3UpdateDiscreteStates" => {
                let mut flags = [false; 5];
                let mut next = 0.0;
                let [a, b, c2, d, e] = &mut flags;
                fmi3UpdateDiscreteStates(c, a, b, c2, d, e, &mut next)
            }
            "fmi3GetNumberOfContinuousStates" => {
                let mut count = 0usize;
                fmi3GetNumberOfContinuousStates(c, &mut count)
            }
            other => panic!("no call for {other}"),
        }
    }
}

/// The states a call sequence leads to: all but Fatal, which none does.
const STATES: &[MachineState] = MachineState::ALL.split_last().unwrap().1;

/// (function, the states the standard allows it in), for a co-simulation FMU
/// without Event Mode whose structural parameter is fixed.
fn standard_table() -> Vec<(&'static str, Vec<MachineState>)> {
    let all = STATES.to_vec();
    vec![
        ("fmi3SetDebugLogging", all.clone()),
        ("fmi3Reset", all.clone()),
        ("fmi3EnterConfigurationMode", vec![Instantiated]),
        ("fmi3ExitConfigurationMode", vec![ConfigurationMode]),
        ("fmi3EnterInitializationMode", vec![Instantiated]),
        ("fmi3ExitInitializationMode", vec![InitializationMode]),
        ("fmi3EnterEventMode", vec![]),
        ("fmi3EnterStepMode", vec![]),
        ("fmi3Terminate", vec![StepMode]),
        ("fmi3GetUInt64", all.clone()),
        // Only n may be read or set in Configuration Mode.
        (
            "fmi3GetFloat64",
            vec![
                Instantiated,
                InitializationMode,
                StepMode,
                Terminated,
                Error,
            ],
        ),
        (
            "fmi3SetFloat64",
            vec![Instantiated, InitializationMode, StepMode, Terminated],
        ),
        ("fmi3SetUInt64", vec![ConfigurationMode]),
        ("fmi3GetFMUState", all),
        (
            "fmi3GetOutputDerivatives",
            vec![StepMode, Terminated, Error],
        ),
        ("fmi3DoStep", vec![StepMode]),
        ("fmi3UpdateDiscreteStates", vec![]),
        ("fmi3GetNumberOfContinuousStates", vec![]),
    ]
}

#[test]
fn every_function_is_accepted_exactly_in_the_states_the_standard_allows() {
    let mut checked = 0;
    for (function, allowed) in standard_table() {
        for &state in STATES {
            let instance = in_state(state);
            let status = call(&instance, state, function);
            if allowed.contains(&state) {
                assert_eq!(status, 0, "{function} in {state:?}: {}", instance.last());
            } else {
                assert_eq!(status, 3, "{function} was accepted in {state:?}");
                let message = instance.last();
                assert!(
                    message.starts_with(function),
                    "{function} in {state:?}: {message}"
                );
            }
            checked += 1;
        }
    }
    println!("{checked} (function, state) pairs as the FMI 3.0 standard says");
}

#[test]
fn bad_inputs_are_refused_with_a_message_naming_them() {
    let refused = |result: Result<Instance, Vec<String>>| match result {
        Ok(_) => panic!("instantiated"),
        Err(log) => log.join("; "),
    };
    let message = refused(Instance::instantiate("{not-this-fmu}", false));
    assert!(
        message.contains("instantiationToken = {not-this-fmu}"),
        "{message}"
    );
    let message = refused(Instance::instantiate(instantiation_token(), true));
    assert!(message.contains("eventModeUsed = true"), "{message}");

    let instance = Instance::new();
    let expect = |status: fmi3Status, words: &[&str]| {
        assert_eq!(status, 3, "accepted; expected {words:?}");
        let message = instance.last();
        for word in words {
            assert!(message.contains(word), "{word} not in: {message}");
        }
    };
    expect(
        instance.set_n(3),
        &[
            "n is a structural parameter",
            "Configuration Mode",
            "Instantiated",
        ],
    );
    assert_eq!(unsafe { fmi3EnterConfigurationMode(instance.pointer) }, 0);
    expect(instance.set_n(0), &["n = 0", "1 to 64"]);
    expect(instance.set_n(65), &["n = 65", "1 to 64"]);
    expect(
        instance.set_float64("q", &[0.0, 0.0]),
        &["q (value reference", "Configuration Mode"],
    );
    assert_eq!(unsafe { fmi3ExitConfigurationMode(instance.pointer) }, 0);
    instance.initialize();
    let mut three = [0.0; 3];
    expect(
        instance.get_float64("v", &mut three),
        &["fmi3GetFloat64", "nValues = 3", "name 2 values"],
    );
    expect(
        instance.set_float64("q", &[0.1]),
        &["nValues = 1", "name 2 values"],
    );
    // The FMI 2.0 FMU's message for its element, under the FMI 3.0 function's name.
    expect(
        instance.set_float64("q", &[f64::NAN, 0.0]),
        &["fmi3SetFloat64: q[1] = NaN: must be a finite number"],
    );
    expect(
        instance.set_float64("M_hat", &[1.0; 3]),
        &["nValues = 3", "name 4 values"],
    );
    let unknown = 999u32;
    let mut one = [0.0];
    expect(
        unsafe { fmi3GetFloat64(instance.pointer, &unknown, 1, one.as_mut_ptr(), 1) },
        &["value reference 999 is not a variable"],
    );
    expect(
        instance.set_float64("time", &[1.0]),
        &["time (value reference 0) is the independent variable: it is read as the current time, never set"],
    );
    expect(
        unsafe { fmi3GetFloat64(instance.pointer, &DOF_REFERENCE, 1, one.as_mut_ptr(), 1) },
        &["n (value reference 1) is UInt64, not Float64"],
    );
    let mut integers = [0i32; 2];
    let v = Instance::vr("v");
    expect(
        unsafe { fmi3GetInt32(instance.pointer, &v, 1, integers.as_mut_ptr(), 2) },
        &["v (value reference", "is Float64, not Int32"],
    );
    expect(
        unsafe { fmi3GetInt8(instance.pointer, &v, 1, std::ptr::null_mut(), 2) },
        &["v (value reference", "no Int8 variables"],
    );
    expect(
        unsafe { fmi3GetFloat64(instance.pointer, &v, 1, std::ptr::null_mut(), 2) },
        &["values[] is NULL"],
    );
    expect(
        unsafe {
            fmi3DoStep(
                instance.pointer,
                0.0,
                1e-3,
                true,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
            )
        },
        &["eventHandlingNeeded is NULL"],
    );
    expect(
        instance.do_step(0.5),
        &["currentCommunicationPoint = 0.5", "fmi3SetFMUState"],
    );
    assert_eq!(
        unsafe { fmi3GetFloat64(std::ptr::null_mut(), &v, 1, one.as_mut_ptr(), 1) },
        3
    );

    // The instance goes on: a step is taken, the torques are those of a fresh instance's.
    assert_eq!(instance.do_step(0.0), 0);
    let fresh = Instance::new();
    fresh.initialize();
    assert_eq!(fresh.do_step(0.0), 0);
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    instance.get_float64("v", &mut a);
    fresh.get_float64("v", &mut b);
    assert_eq!(a, b);

    // Serialized states: a corrupted byte, and a state of another size.
    let bytes = instance.serialized();
    let mut corrupted = bytes.clone();
    corrupted[bytes.len() / 2] ^= 0xff;
    expect(instance.restore(&corrupted), &["checksum mismatch"]);
    let seven = Instance::new();
    assert_eq!(unsafe { fmi3EnterConfigurationMode(seven.pointer) }, 0);
    assert_eq!(seven.set_n(7), 0);
    assert_eq!(unsafe { fmi3ExitConfigurationMode(seven.pointer) }, 0);
    seven.initialize();
    expect(
        instance.restore(&seven.serialized()),
        &["for 7 joints", "has 2"],
    );
}

/// `time` reads as the current time, alone or among arrays, as the
/// standard's reference master records it with the outputs.
#[test]
fn the_independent_variable_reads_as_the_current_time() {
    let instance = Instance::new();
    instance.initialize();
    assert_eq!(instance.do_step(0.0), 0);
    let references = [
        Instance::vr("v"),
        Instance::vr("time"),
        Instance::vr("kappa"),
    ];
    let mut values = [f64::NAN; 4];
    let status = unsafe {
        fmi3GetFloat64(
            instance.pointer,
            references.as_ptr(),
            3,
            values.as_mut_ptr(),
            4,
        )
    };
    assert_eq!(status, 0, "{}", instance.last());
    let (mut v, mut kappa) = ([0.0; 2], [0.0]);
    assert_eq!(instance.get_float64("v", &mut v), 0);
    assert_eq!(instance.get_float64("kappa", &mut kappa), 0);
    assert_eq!(values, [v[0], v[1], 1e-3, kappa[0]]);
    let status = unsafe {
        fmi3GetFloat64(
            instance.pointer,
            references.as_ptr(),
            3,
            values.as_mut_ptr(),
            3,
        )
    };
    assert_eq!(status, 3);
    assert!(
        instance
            .last()
            .contains("nValues = 3: the 3 value references name 4 values (2 joints)"),
        "{}",
        instance.last()
    );
}

#[test]
fn a_master_that_sets_n_in_configuration_mode_gets_an_fmu_of_that_size() {
    let packaged = package3();
    let fmu = Fmu3::load(&packaged.path).unwrap();
    let n_reference = fmu.value_reference("n").unwrap();
    let (v, m_hat) = (
        fmu.value_reference("v").unwrap(),
        fmu.value_reference("M_hat").unwrap(),
    );
    for n in [1usize, 5, 64] {
        let slave = fmu.instantiate("sized", false).unwrap();
        slave.enter_configuration_mode().unwrap();
        slave.set_uint64(&[n_reference], &[n as u64]).unwrap();
        slave.exit_configuration_mode().unwrap();
        slave.enter_initialization_mode(0.0).unwrap();
        let mut size = [0u64];
        slave.get_uint64(&[n_reference], &mut size).unwrap();
        assert_eq!(size[0], n as u64);
        let identity: Vec<f64> = (0..n * n)
            .map(|k| if k % n == k / n { 2.0 } else { 0.0 })
            .collect();
        slave.set_float64(&[m_hat], &identity).unwrap();
        slave.exit_initialization_mode().unwrap();
        slave.do_step(0.0, 1e-3).unwrap();
        let mut torques = vec![f64::NAN; n];
        slave.get_float64(&[v], &mut torques).unwrap();
        assert!(torques.iter().all(|x| x.is_finite()));
        let mut rates = vec![f64::NAN; n];
        slave
            .get_output_derivatives(&[v], &[1], &mut rates)
            .unwrap();
        assert!(rates.iter().all(|x| x.is_finite()));
        let mut short = vec![0.0; n + 1];
        let error = slave.get_float64(&[v], &mut short).unwrap_err();
        assert!(
            error.to_string().contains(&format!("name {n} values")),
            "{error}"
        );
        // A reset brings n back to its start value.
        slave.reset().unwrap();
        slave.enter_initialization_mode(0.0).unwrap();
        slave.get_uint64(&[n_reference], &mut size).unwrap();
        assert_eq!(size[0], 2);
    }
}

/// The description of scalars for 3 joints: its token makes an instance of
/// that form, whose every element has a value reference of its own (that of
/// the FMI 2.0 FMU plus 2), `n` fixed at 3, refusals naming the element.
#[test]
fn the_fmu_of_scalars_names_every_element_and_keeps_n_fixed() {
    use ftc_fmu::fmi3::{description::model_description_of, Form};
    let form = Form::scalars(3);
    let (text, token) = model_description_of(form);
    assert!(
        text.contains(r#"name="M_hat[2,3]""#),
        "each element declared"
    );
    assert!(!text.contains("<Dimension"), "no arrays");
    let instance = Instance::instantiate(&token, false).unwrap();
    let element = |name: &str| {
        let fmi2 = ftc_fmu::variables::variables(3)
            .into_iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no element {name}"));
        fmi2.value_reference + 2
    };
    unsafe {
        assert_eq!(fmi3EnterConfigurationMode(instance.pointer), 0);
        assert_eq!(instance.set_n(3), 0);
        assert_ne!(instance.set_n(2), 0);
        assert!(
            instance.last().contains("n = 2") && instance.last().contains("scalars for 3 joints"),
            "{}",
            instance.last()
        );
        assert_eq!(fmi3ExitConfigurationMode(instance.pointer), 0);
    }
    let q: Vec<u32> = ["q[1]", "q[2]", "q[3]"].map(element).to_vec();
    unsafe {
        assert_eq!(
            fmi3SetFloat64(instance.pointer, q.as_ptr(), 3, [0.1, 0.2, 0.3].as_ptr(), 3),
            0
        );
        // One value per reference: three references, two values.
        assert_ne!(
            fmi3SetFloat64(instance.pointer, q.as_ptr(), 3, [0.1, 0.2].as_ptr(), 2),
            0
        );
        assert!(
            instance.last().contains("nValues = 2"),
            "{}",
            instance.last()
        );
        let mu = element("mu");
        let mut value = [0i32];
        assert_ne!(
            fmi3GetInt32(instance.pointer, &q[1], 1, value.as_mut_ptr(), 1),
            0
        );
        assert!(
            instance
                .last()
                .starts_with("fmi3GetInt32: q[2] (value reference"),
            "{}",
            instance.last()
        );
        let mut x = [0.0];
        assert_eq!(
            fmi3GetFloat64(instance.pointer, &mu, 1, x.as_mut_ptr(), 1),
            0
        );
    }
    instance.initialize();
    assert_eq!(instance.do_step(0.0), 0);
    let v: Vec<u32> = ["v[1]", "v[2]", "v[3]"].map(element).to_vec();
    let mut torques = [f64::NAN; 3];
    unsafe {
        assert_eq!(
            fmi3GetFloat64(instance.pointer, v.as_ptr(), 3, torques.as_mut_ptr(), 3),
            0
        );
    }
    assert!(torques.iter().all(|t| t.is_finite()), "{torques:?}");
}

/// rust-fmi's fmi-sim (0.7.0, built by `tests/install.sh`), set to `$FMI_SIM`
/// or found under target/fmi-sim.
fn fmi_sim() -> std::path::PathBuf {
    std::env::var_os("FMI_SIM").map_or_else(
        || std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fmi-sim/bin/fmi-sim"),
        std::path::PathBuf::from,
    )
}

/// fmi-sim runs the FMI 3.0 FMU of scalars and the FMI 2.0 FMU on the
/// open-loop signal of `tests/data`, logging nothing: the torques agree with
/// each other and with the Rust master's to 1e-12 (fmi-sim's time grid adds
/// its steps, so the last bits move).
#[test]
fn fmi_sim_runs_the_fmi3_fmu_of_scalars_as_the_fmi2_fmu() {
    let (folder, signal, scalars, two) = scalars_beside_fmi2();
    // fmi-sim names the time column `time`.
    let text = std::fs::read_to_string(&signal).unwrap();
    let inputs = folder.path().join("inputs.csv");
    std::fs::write(&inputs, text.replacen("t,", "time,", 1)).unwrap();
    let (_, rows) = common::read_csv(&signal);
    let stop = rows.last().unwrap()[0].to_string();
    let program = fmi_sim();
    let mut runs = Vec::new();
    for fmu in [&scalars, &two.path] {
        let out = folder.path().join("torques.csv");
        let output = std::process::Command::new(&program)
            .arg("--model")
            .arg(fmu)
            .arg("-i")
            .arg(&inputs)
            .arg("-o")
            .arg(&out)
            .args(["co-simulation", "--step", "1e-3", "-n", "0", "-f", &stop])
            .output()
            .unwrap_or_else(|e| {
                panic!("{}: {e} (sh tests/install.sh builds it)", program.display())
            });
        let log = format!(
            "{}{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        assert!(output.status.success(), "{}: {log}", fmu.display());
        for line in log.lines() {
            assert!(
                line.starts_with("Recorded outputs at time"),
                "fmi-sim logged: {line}"
            );
        }
        let (header, recorded) = common::read_csv(&out);
        let columns: Vec<usize> = ["v[1]", "v[2]"]
            .iter()
            .map(|name| header.iter().position(|h| h == name).unwrap())
            .collect();
        let torques: Vec<Vec<f64>> = recorded[1..]
            .iter()
            .map(|row| columns.iter().map(|&c| row[c]).collect())
            .collect();
        runs.push(torques);
    }
    let rust = common::open_loop_torques(&Fmu::load(&two.path).unwrap(), &signal);
    let (between, against_rust) = (
        common::largest_difference(&runs[0], &runs[1]),
        common::largest_difference(&runs[0], &rust),
    );
    println!("fmi-sim: FMI 3.0 against FMI 2.0 {between:e} N m, against the Rust master {against_rust:e} N m");
    assert!(
        between <= 1e-12 && against_rust <= 1e-12,
        "{between:e}, {against_rust:e} N m"
    );
}
