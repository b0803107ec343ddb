//! Bad arguments at every entry point of the C ABI: NULL pointers, empty and
//! mismatched batches, out-of-range references, wrong types, strings. Each is
//! refused (or, where the standard allows, accepted as a no-op), nothing
//! crashes, and the instance's outputs and later steps are unchanged.

mod common;

use ftc_fmi2::Status;
use ftc_fmi2::*;
use ftc_master::{Fmu, Slave};
use std::ptr::{null, null_mut};

const ERROR: fmi2Status = Status::Error as fmi2Status;
const OK: fmi2Status = Status::Ok as fmi2Status;

fn started(fmu: &Fmu) -> Slave<'_> {
    let slave = fmu.instantiate("abuse", false).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    let q = [
        fmu.value_reference("q[1]").unwrap(),
        fmu.value_reference("q[2]").unwrap(),
    ];
    slave.set_real(&q, &[0.3, -0.4]).unwrap();
    slave.do_step(0.0, 1e-3).unwrap();
    slave
}

fn outputs(fmu: &Fmu, slave: &Slave) -> Vec<f64> {
    let references: Vec<u32> = ["v[1]", "v[2]", "s[1]", "e_norm", "kappa"]
        .iter()
        .map(|n| fmu.value_reference(n).unwrap())
        .collect();
    let mut values = vec![0.0; references.len()];
    slave.get_real(&references, &mut values).unwrap();
    values
}

#[test]
fn null_component_everywhere() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let f = fmu.functions();
    let c = null_mut();
    let (mut real, mut integer, mut state) = (0.0, 0, null_mut());
    let vr = 0u32;
    unsafe {
        let statuses = [
            (f.set_debug_logging)(c, 1, 0, null()),
            (f.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            (f.enter_initialization_mode)(c),
            (f.exit_initialization_mode)(c),
            (f.terminate)(c),
            (f.reset)(c),
            (f.get_real)(c, &vr, 1, &mut real),
            (f.get_integer)(c, &vr, 1, &mut integer),
            (f.set_real)(c, &vr, 1, &1.0),
            (f.set_integer)(c, &vr, 1, &1),
            (f.get_fmu_state)(c, &mut state),
            (f.set_fmu_state)(c, state),
            (f.free_fmu_state)(c, &mut state),
            (f.do_step)(c, 0.0, 1e-3, 1),
            (f.cancel_step)(c),
            (f.get_status)(c, 0, &mut integer),
            (f.get_real_status)(c, 2, &mut real),
        ];
        assert!(statuses.iter().all(|&s| s == ERROR), "{statuses:?}");
        (f.free_instance)(c);
        assert_eq!(CStrText::of((f.get_version)()), "2.0");
        assert_eq!(CStrText::of((f.get_types_platform)()), "default");
    }
}

struct CStrText;
impl CStrText {
    unsafe fn of(pointer: *const std::ffi::c_char) -> String {
        unsafe { std::ffi::CStr::from_ptr(pointer) }
            .to_string_lossy()
            .into_owned()
    }
}

#[test]
fn null_arrays_empty_batches_and_bad_references() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = started(&fmu);
    let reference = outputs(&fmu, &slave);
    let f = fmu.functions();
    let c = slave.component();
    let q1 = fmu.value_reference("q[1]").unwrap();
    let mut real = [0.0; 4];
    let mut integer = [0; 4];
    let count = fmu.description().model_variables.variables.len() as u32;
    unsafe {
        // nvr = 0 with NULL arrays is a no-op.
        assert_eq!((f.get_real)(c, null(), 0, null_mut()), OK);
        assert_eq!((f.set_real)(c, null(), 0, null()), OK);
        assert_eq!((f.get_integer)(c, null(), 0, null_mut()), OK);
        assert_eq!((f.set_integer)(c, null(), 0, null()), OK);
        // NULL arrays with nvr > 0 are refused.
        assert_eq!((f.get_real)(c, null(), 2, real.as_mut_ptr()), ERROR);
        assert_eq!((f.get_real)(c, &q1, 1, null_mut()), ERROR);
        assert_eq!((f.set_real)(c, null(), 2, real.as_ptr()), ERROR);
        assert_eq!((f.set_real)(c, &q1, 1, null()), ERROR);
        assert_eq!((f.set_integer)(c, &q1, 1, null()), ERROR);
        assert_eq!(
            (f.get_real_output_derivatives)(c, &q1, 1, null(), real.as_mut_ptr()),
            ERROR
        );
        assert_eq!(
            (f.set_real_input_derivatives)(c, &q1, 1, null(), real.as_ptr()),
            ERROR
        );
        // Out of range, wrong type, huge counts.
        for bad in [count, count + 1, u32::MAX] {
            assert_eq!((f.get_real)(c, &bad, 1, real.as_mut_ptr()), ERROR);
            assert_eq!((f.set_real)(c, &bad, 1, &1.0), ERROR);
            assert_eq!((f.get_integer)(c, &bad, 1, integer.as_mut_ptr()), ERROR);
        }
        assert_eq!((f.get_integer)(c, &q1, 1, integer.as_mut_ptr()), ERROR);
        assert_eq!((f.get_real)(c, &q1, usize::MAX, real.as_mut_ptr()), ERROR);
        // Booleans and strings: this FMU has none.
        let mut boolean = 0;
        let mut text: fmi2String = null();
        let hello = c"hello".as_ptr();
        assert_eq!((f.get_boolean)(c, &q1, 1, &mut boolean), ERROR);
        assert_eq!((f.set_boolean)(c, &q1, 1, &1), ERROR);
        assert_eq!((f.get_string)(c, &q1, 1, &mut text), ERROR);
        assert_eq!((f.set_string)(c, &q1, 1, &hello), ERROR);
        assert_eq!((f.set_string)(c, &q1, 1, null()), ERROR);
        // Huge but finite inputs are stored; the step they would break is refused.
        assert_eq!(
            (f.set_real)(c, &fmu.value_reference("qddot[1]").unwrap(), 1, &f64::MAX),
            OK
        );
        assert_eq!((f.do_step)(c, 1e-3, 1e-3, 1), ERROR);
        assert_eq!(
            (f.set_real)(c, &fmu.value_reference("qddot[1]").unwrap(), 1, &0.0),
            OK
        );
        // Debug logging: NULL list, NULL entry, unknown category.
        assert_eq!((f.set_debug_logging)(c, 1, 2, null()), ERROR);
        let with_null = [c"logCalls".as_ptr(), null()];
        assert_eq!((f.set_debug_logging)(c, 1, 2, with_null.as_ptr()), ERROR);
        let unknown = [c"logEverything".as_ptr()];
        assert_eq!((f.set_debug_logging)(c, 1, 1, unknown.as_ptr()), ERROR);
        let known = [c"logStatusWarning".as_ptr()];
        assert_eq!((f.set_debug_logging)(c, 1, 1, known.as_ptr()), OK);
        // Status getters: NULL value, unknown kind, kinds this FMU does not provide.
        let mut status = 0;
        assert_eq!((f.get_status)(c, 0, null_mut()), ERROR);
        assert_eq!((f.get_status)(c, 17, &mut status), ERROR);
        assert_eq!((f.get_status)(c, 0, &mut status), OK);
        assert_eq!(status, OK);
        assert_eq!(
            (f.get_integer_status)(c, 0, integer.as_mut_ptr()),
            Status::Discard as fmi2Status
        );
        assert_eq!(
            (f.get_string_status)(c, 1, &mut text),
            Status::Discard as fmi2Status
        );
        let mut terminated = 1;
        assert_eq!((f.get_boolean_status)(c, 3, &mut terminated), OK);
        assert_eq!(terminated, FMI2_FALSE);
        // FMU state calls with NULL where a pointer is needed, and short buffers.
        assert_eq!((f.get_fmu_state)(c, null_mut()), ERROR);
        let mut state = null_mut();
        assert_eq!((f.get_fmu_state)(c, &mut state), OK);
        assert_eq!((f.serialized_fmu_state_size)(c, state, null_mut()), ERROR);
        let mut size = 0;
        assert_eq!((f.serialized_fmu_state_size)(c, state, &mut size), OK);
        let mut buffer = vec![0 as fmi2Byte; size];
        assert_eq!(
            (f.serialize_fmu_state)(c, state, buffer.as_mut_ptr(), size - 1),
            ERROR
        );
        assert_eq!((f.serialize_fmu_state)(c, state, null_mut(), size), ERROR);
        assert_eq!(
            (f.serialize_fmu_state)(c, state, buffer.as_mut_ptr(), size),
            OK
        );
        assert_eq!(
            (f.deserialize_fmu_state)(c, null(), size, &mut state),
            ERROR
        );
        assert_eq!(
            (f.deserialize_fmu_state)(c, buffer.as_ptr(), size, null_mut()),
            ERROR
        );
        assert_eq!((f.free_fmu_state)(c, null_mut()), OK);
        assert_eq!((f.free_fmu_state)(c, &mut state), OK);
        // Directional derivatives are not provided.
        assert_eq!(
            (f.get_directional_derivative)(c, &q1, 1, &q1, 1, real.as_ptr(), real.as_mut_ptr()),
            ERROR
        );
    }
    assert_eq!(
        outputs(&fmu, &slave),
        reference,
        "the refusals left the outputs as they were"
    );
    slave.do_step(1e-3, 1e-3).unwrap();
    let messages: Vec<String> = slave.log().into_iter().map(|r| r.message).collect();
    for expected in [
        "vr[] is NULL with 2 elements",
        "value[] is NULL",
        "cannot be addressed",
        "no Boolean variables",
        "no String variables",
        "unknown log category 'logEverything'",
        "status kind 17",
        "the FMU state needs",
    ] {
        assert!(
            messages.iter().any(|m| m.contains(expected)),
            "no message mentions {expected:?}: {messages:#?}"
        );
    }
}

#[test]
fn instantiate_refuses_missing_arguments() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let f = fmu.functions();
    let guid = std::ffi::CString::new(fmu.guid()).unwrap();
    let resources = std::ffi::CString::new(fmu.resource_uri()).unwrap();
    let callbacks = fmi2CallbackFunctions::default();
    unsafe {
        assert!((f.instantiate)(
            c"x".as_ptr(),
            1,
            guid.as_ptr(),
            resources.as_ptr(),
            null(),
            0,
            0
        )
        .is_null());
        assert!((f.instantiate)(
            c"x".as_ptr(),
            1,
            null(),
            resources.as_ptr(),
            &callbacks,
            0,
            0
        )
        .is_null());
        assert!(
            (f.instantiate)(c"x".as_ptr(), 1, guid.as_ptr(), null(), &callbacks, 0, 0).is_null()
        );
        assert!((f.instantiate)(
            c"x".as_ptr(),
            7,
            guid.as_ptr(),
            resources.as_ptr(),
            &callbacks,
            0,
            0
        )
        .is_null());
        assert!((f.instantiate)(
            c"x".as_ptr(),
            1,
            guid.as_ptr(),
            c"file:///nonexistent/resources".as_ptr(),
            &callbacks,
            0,
            0
        )
        .is_null());
        let unnamed = (f.instantiate)(
            null(),
            1,
            guid.as_ptr(),
            resources.as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(!unnamed.is_null(), "a missing instance name is tolerated");
        (f.free_instance)(unnamed);
    }
}

#[test]
fn torque_saturation_holds_the_limit_and_reports_it() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = fmu.instantiate("limited", false).unwrap();
    slave.enter_initialization_mode().unwrap();
    let limits = [
        fmu.value_reference("torque_limit[1]").unwrap(),
        fmu.value_reference("torque_limit[2]").unwrap(),
    ];
    let error = slave.set_real(&limits[..1], &[-1.0]).unwrap_err();
    assert!(
        error.messages[0].contains("torque_limit[1] = -1: must be >= 0"),
        "{error}"
    );
    slave
        .set_real(&[fmu.value_reference("v_start[1]").unwrap()], &[20.0])
        .unwrap();
    slave.set_real(&limits, &[10.0, 0.0]).unwrap();
    let error = slave.exit_initialization_mode().unwrap_err();
    assert!(
        error.messages[0].contains("v_start = 20, torque_limit = 10"),
        "{error}"
    );
    slave
        .set_real(&[fmu.value_reference("v_start[1]").unwrap()], &[0.0])
        .unwrap();
    slave.exit_initialization_mode().unwrap();

    // A large error drives joint 1 into its limit; joint 2 has none.
    let q = [
        fmu.value_reference("q[1]").unwrap(),
        fmu.value_reference("q[2]").unwrap(),
    ];
    slave.set_real(&q, &[1.5, 1.5]).unwrap();
    let v = [
        fmu.value_reference("v[1]").unwrap(),
        fmu.value_reference("v[2]").unwrap(),
    ];
    let saturated = fmu.value_reference("saturated").unwrap();
    let (mut torque, mut previous, mut rate, mut count) =
        ([0.0f64; 2], [0.0f64; 2], [0.0; 2], [0.0]);
    let mut seen_saturated = false;
    for k in 0..2000 {
        slave.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        slave.get_real(&v, &mut torque).unwrap();
        slave.get_real(&[saturated], &mut count).unwrap();
        slave
            .get_real_output_derivatives(&v, &[1, 1], &mut rate)
            .unwrap();
        assert!(
            torque[0].abs() <= 10.0,
            "v[1] = {} beyond its limit",
            torque[0]
        );
        assert_eq!(
            count[0] == 1.0,
            torque[0].abs() == 10.0,
            "saturated counts joint 1 exactly when it is at its limit"
        );
        for i in 0..2 {
            assert!(
                (previous[i] + 1e-3 * rate[i] - torque[i]).abs() < 1e-9,
                "dv/dt is the rate applied"
            );
        }
        seen_saturated |= count[0] == 1.0;
        previous = torque;
    }
    assert!(seen_saturated, "the limit was never reached");
    assert!(
        torque[1].abs() > 10.0,
        "joint 2 is not limited: v[2] = {}",
        torque[1]
    );
}

#[test]
fn library_saturation_in_closed_loop_keeps_the_torque_within_limits() {
    use ftc_law::{Controller, Parameters};
    use ftc_sim::plant::PlanarArm;
    use ftc_sim::reference::Sinusoids;
    use ftc_sim::{simulate, Hold, SimConfig};
    let mut controller = Controller::new(&Parameters::default(), &[0.0, 0.0]).unwrap();
    controller.set_torque_limits(&[30.0, 8.0]).unwrap();
    let trace = simulate(
        &mut controller,
        &PlanarArm::section7(),
        &Sinusoids::section7(),
        &SimConfig::section7(Hold::FirstOrder),
    )
    .unwrap();
    let peak: Vec<f64> = (0..2)
        .map(|i| {
            trace
                .samples
                .iter()
                .map(|s| s.v()[i].abs())
                .fold(0.0, f64::max)
        })
        .collect();
    assert!(peak[0] <= 30.0 && peak[1] <= 8.0, "peaks {peak:?}");
    assert!(
        (peak[0] - 30.0).abs() < 1e-12,
        "the limit of joint 1 was reached ({})",
        peak[0]
    );
    let late = trace.max_error_after(4.0);
    assert!(
        late < 1e-4,
        "after the saturated transient the error converges: {late:e}"
    );
}
