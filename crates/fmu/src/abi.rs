//! The exported FMI 2.0 co-simulation functions. Each turns its pointers into
//! slices (refusing NULL where data is needed), runs the safe instance code
//! inside `catch_unwind`, and returns the status; nothing else happens here.
#![allow(unsafe_code, non_snake_case)]

use super::description::read_packaged_description;
use super::instance::{FmiError, FmuStates, Function, Instance, Logger, Snapshot, StatusValue};
use super::state;
use super::{Category, Status};
use ftc_fmi2::*;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What an `fmi2Component` points to.
struct Component {
    instance: Instance,
    /// FMU states handed out and not yet freed: a pointer the master passes
    /// back is looked up here, never dereferenced.
    states: FmuStates,
}

struct CallbackLogger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
}

impl Logger for CallbackLogger {
    fn log(&self, status: Status, category: Category, message: &str) {
        // The master formats `message` like printf: escape '%', drop NULs.
        let escaped = message.replace('%', "%%").replace('\0', " ");
        let message = CString::new(escaped).unwrap_or_default();
        unsafe {
            (self.callback)(
                self.environment,
                self.instance_name.as_ptr(),
                status as fmi2Status,
                category.c_name().as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `body` on the instance behind `c`: NULL gives fmi2Error, a panic puts
/// the instance in the error state and gives fmi2Error, both logged.
unsafe fn with_component(
    c: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Component) -> Result<Status, FmiError>,
) -> fmi2Status {
    let Some(component) = (unsafe { (c as *mut Component).as_mut() }) else {
        return Status::Error as fmi2Status;
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let result = match component.instance.check_state(function) {
            Ok(()) => body(component),
            Err(refusal) => Err(refusal),
        };
        component.instance.conclude(function, result)
    }));
    match outcome {
        Ok(status) => status as fmi2Status,
        Err(payload) => {
            component.instance.enter_error_state();
            let message = format!(
                "{}: internal error: {}",
                function.name(),
                panic_message(&*payload)
            );
            let _ = catch_unwind(AssertUnwindSafe(|| {
                component
                    .instance
                    .log(Status::Error, Category::Error, &message)
            }));
            Status::Error as fmi2Status
        }
    }
}

unsafe fn with_instance(
    c: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance) -> Result<(), FmiError>,
) -> fmi2Status {
    unsafe {
        with_component(c, function, |component| {
            body(&mut component.instance).map(|()| Status::Ok)
        })
    }
}

/// `n` elements at `pointer`; NULL is refused unless `n` is 0.
unsafe fn slice<'a, T>(pointer: *const T, n: usize, name: &str) -> Result<&'a [T], FmiError> {
    if n == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        return Err(FmiError::error(format!("{name} is NULL with {n} elements")));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(FmiError::error(format!(
            "{name}: {n} elements cannot be addressed"
        )));
    }
    Ok(unsafe { std::slice::from_raw_parts(pointer, n) })
}

unsafe fn slice_mut<'a, T>(pointer: *mut T, n: usize, name: &str) -> Result<&'a mut [T], FmiError> {
    unsafe { slice(pointer as *const T, n, name)? };
    Ok(if n == 0 {
        &mut []
    } else {
        unsafe { std::slice::from_raw_parts_mut(pointer, n) }
    })
}

unsafe fn out<'a, T>(pointer: *mut T, name: &str) -> Result<&'a mut T, FmiError> {
    unsafe { pointer.as_mut() }.ok_or_else(|| FmiError::error(format!("{name} is NULL")))
}

unsafe fn text<'a>(pointer: fmi2String, name: &str) -> Result<&'a str, String> {
    if pointer.is_null() {
        return Err(format!("{name} is NULL"));
    }
    unsafe { CStr::from_ptr(pointer) }
        .to_str()
        .map_err(|_| format!("{name} is not UTF-8"))
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let instantiate = || -> fmi2Component {
        let Some(functions) = (unsafe { functions.as_ref() }) else {
            return std::ptr::null_mut();
        };
        let name = unsafe { text(instanceName, "instanceName") }
            .unwrap_or("")
            .to_string();
        let logger = functions.logger.map(|callback| CallbackLogger {
            callback,
            environment: functions.componentEnvironment,
            instance_name: CString::new(name.clone()).unwrap_or_default(),
        });
        let refuse = |message: String| -> fmi2Component {
            if let Some(logger) = &logger {
                logger.log(
                    Status::Error,
                    Category::Error,
                    &format!("fmi2Instantiate: {message}"),
                );
            }
            std::ptr::null_mut()
        };
        if fmuType != FMI2_CO_SIMULATION {
            return refuse(format!(
                "fmuType = {fmuType}: this FMU supports co-simulation (1) only"
            ));
        }
        let (guid, location) = match unsafe {
            (
                text(fmuGUID, "fmuGUID"),
                text(fmuResourceLocation, "fmuResourceLocation"),
            )
        } {
            (Ok(guid), Ok(location)) => (guid, location),
            (Err(e), _) | (_, Err(e)) => return refuse(e),
        };
        let packaged = match read_packaged_description(location) {
            Ok(packaged) => packaged,
            Err(e) => return refuse(e),
        };
        if guid != packaged.guid {
            return refuse(format!(
                "fmuGUID = {guid} does not match the packaged description's {} ({} joints)",
                packaged.guid, packaged.dof
            ));
        }
        let logger = logger.map(|l| Box::new(l) as Box<dyn Logger>);
        let instance = Instance::new(packaged.dof, logger, loggingOn != FMI2_FALSE);
        Box::into_raw(Box::new(Component {
            instance,
            states: FmuStates::default(),
        })) as fmi2Component
    };
    catch_unwind(AssertUnwindSafe(instantiate)).unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is NULL or an instance of this FMU not yet freed.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }));
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance(c, Function::SetDebugLogging, |instance| {
            let pointers = slice(categories, nCategories, "categories[]")?;
            let mut names = Vec::with_capacity(pointers.len());
            for &pointer in pointers {
                names.push(text(pointer, "a category").map_err(FmiError::error)?);
            }
            instance.set_debug_logging(loggingOn != FMI2_FALSE, &names)
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, Function::SetupExperiment, |instance| {
            instance.setup_experiment(startTime)
        })
    }
}

/// # Safety
/// `c` is an instance of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(
            c,
            Function::EnterInitializationMode,
            Instance::enter_initialization_mode,
        )
    }
}

/// # Safety
/// `c` is an instance of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(
            c,
            Function::ExitInitializationMode,
            Instance::exit_initialization_mode,
        )
    }
}

/// # Safety
/// `c` is an instance of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, Function::Terminate, Instance::terminate) }
}

/// # Safety
/// `c` is an instance of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, Function::Reset, Instance::reset) }
}

/// The eight `fmi2Get<Type>` and `fmi2Set<Type>` exports: the references and
/// the values as slices, then the instance's access.
macro_rules! value_access {
    ($($export:ident: $function:ident, $values:ty, $as_slice:ident, $access:expr;)*) => {$(
        /// # Safety
        /// The arguments follow the FMI 2.0 standard.
        #[no_mangle]
        pub unsafe extern "C" fn $export(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: $values,
        ) -> fmi2Status {
            unsafe {
                with_instance(c, Function::$function, |instance| {
                    let value_references = slice(vr, nvr, "vr[]")?;
                    let values = $as_slice(value, nvr, "value[]")?;
                    $access(instance, value_references, values)
                })
            }
        }
    )*};
}

/// This FMU has no Boolean or String variables: every reference is refused.
fn refuse<T>(function: Function) -> impl Fn(&mut Instance, &[u32], T) -> Result<(), FmiError> {
    move |instance, value_references, _| instance.refuse_untyped(function, value_references)
}

value_access! {
    fmi2GetReal: GetReal, *mut fmi2Real, slice_mut, Instance::get_real;
    fmi2GetInteger: GetInteger, *mut fmi2Integer, slice_mut, Instance::get_integer;
    fmi2GetBoolean: GetBoolean, *mut fmi2Boolean, slice_mut, refuse(Function::GetBoolean);
    fmi2GetString: GetString, *mut fmi2String, slice_mut, refuse(Function::GetString);
    fmi2SetReal: SetReal, *const fmi2Real, slice, Instance::set_real;
    fmi2SetInteger: SetInteger, *const fmi2Integer, slice, Instance::set_integer;
    fmi2SetBoolean: SetBoolean, *const fmi2Boolean, slice, refuse(Function::SetBoolean);
    fmi2SetString: SetString, *const fmi2String, slice, refuse(Function::SetString);
}

/// The handle a master holds for one of the instance's FMU states.
fn handle(state: fmi2FMUstate) -> usize {
    state as usize
}

/// Stores `snapshot` in `*state`: in place when it already holds one of this
/// instance's states, as a new state otherwise.
fn store(component: &mut Component, state: &mut fmi2FMUstate, snapshot: Snapshot) {
    *state = component.states.store(handle(*state), snapshot) as fmi2FMUstate;
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_component(c, Function::GetFMUstate, |component| {
            let state = out(FMUstate, "FMUstate")?;
            let snapshot = component.instance.snapshot();
            store(component, state, snapshot);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_component(c, Function::SetFMUstate, |component| {
            let snapshot = component.states.get(handle(FMUstate))?.clone();
            component.instance.restore(&snapshot)?;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_component(c, Function::FreeFMUstate, |component| {
            let Some(state) = FMUstate.as_mut() else {
                return Ok(Status::Ok);
            };
            if state.is_null() {
                return Ok(Status::Ok);
            }
            component.states.free(handle(*state))?;
            *state = std::ptr::null_mut();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_component(c, Function::SerializedFMUstateSize, |component| {
            let size = out(size, "size")?;
            *size = state::serialize(component.states.get(handle(FMUstate))?).len();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_component(c, Function::SerializeFMUstate, |component| {
            let bytes = state::serialize(component.states.get(handle(FMUstate))?);
            if size < bytes.len() {
                return Err(FmiError::error(format!(
                    "size = {size}: the FMU state needs {} bytes (fmi2SerializedFMUstateSize)",
                    bytes.len()
                )));
            }
            let buffer = slice_mut(serializedState as *mut u8, bytes.len(), "serializedState")?;
            buffer.copy_from_slice(&bytes);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_component(c, Function::DeSerializeFMUstate, |component| {
            let state = out(FMUstate, "FMUstate")?;
            let snapshot = state::deserialize(slice(
                serializedState as *const u8,
                size,
                "serializedState",
            )?)?;
            component.instance.validate(&snapshot)?;
            store(component, state, snapshot);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, Function::GetDirectionalDerivative, |_instance| {
            Err(FmiError::error(
                "not provided (providesDirectionalDerivative = false)",
            ))
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with_component(c, Function::SetRealInputDerivatives, |component| {
            component.instance.set_real_input_derivatives(
                slice(vr, nvr, "vr[]")?,
                slice(order, nvr, "order[]")?,
                slice(value, nvr, "value[]")?,
            )
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, Function::GetRealOutputDerivatives, |instance| {
            instance.get_real_output_derivatives(
                slice(vr, nvr, "vr[]")?,
                slice(order, nvr, "order[]")?,
                slice_mut(value, nvr, "value[]")?,
            )
        })
    }
}

/// # Safety
/// `c` is an instance of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance(c, Function::DoStep, |instance| {
            instance.do_step(currentCommunicationPoint, communicationStepSize)
        })
    }
}

/// # Safety
/// `c` is an instance of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, Function::CancelStep, |_instance| {
            Err(FmiError::error(
                "no step is in progress: fmi2DoStep completes synchronously",
            ))
        })
    }
}

unsafe fn status_of<T>(
    c: fmi2Component,
    function: Function,
    kind: fmi2StatusKind,
    value: *mut T,
    pick: impl FnOnce(StatusValue) -> Option<T>,
) -> fmi2Status {
    unsafe {
        with_instance(c, function, |instance| {
            let value = out(value, "value")?;
            let status = instance.get_status(function, kind)?;
            *value = pick(status).expect("get_status answers each function with its own type");
            Ok(())
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    unsafe {
        status_of(c, Function::GetStatus, s, value, |v| match v {
            StatusValue::Status(status) => Some(status as fmi2Status),
            _ => None,
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        status_of(c, Function::GetRealStatus, s, value, |v| match v {
            StatusValue::Real(x) => Some(x),
            _ => None,
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { status_of(c, Function::GetIntegerStatus, s, value, |_| None) }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        status_of(c, Function::GetBooleanStatus, s, value, |v| match v {
            StatusValue::Boolean(b) => Some(if b { FMI2_TRUE } else { FMI2_FALSE }),
            _ => None,
        })
    }
}

/// # Safety
/// The arguments follow the FMI 2.0 standard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe { status_of(c, Function::GetStringStatus, s, value, |_| None) }
}

// Every export has the type of fmi2FunctionTypes.h, checked at compile time.
const _: [(); 0] = {
    let _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
    let _: fmi2GetVersionTYPE = fmi2GetVersion;
    let _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;
    let _: fmi2InstantiateTYPE = fmi2Instantiate;
    let _: fmi2FreeInstanceTYPE = fmi2FreeInstance;
    let _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;
    let _: fmi2ComponentTYPE = fmi2EnterInitializationMode;
    let _: fmi2ComponentTYPE = fmi2ExitInitializationMode;
    let _: fmi2ComponentTYPE = fmi2Terminate;
    let _: fmi2ComponentTYPE = fmi2Reset;
    let _: fmi2ComponentTYPE = fmi2CancelStep;
    let _: fmi2GetRealTYPE = fmi2GetReal;
    let _: fmi2GetIntegerTYPE = fmi2GetInteger;
    let _: fmi2GetBooleanTYPE = fmi2GetBoolean;
    let _: fmi2GetStringTYPE = fmi2GetString;
    let _: fmi2SetRealTYPE = fmi2SetReal;
    let _: fmi2SetIntegerTYPE = fmi2SetInteger;
    let _: fmi2SetBooleanTYPE = fmi2SetBoolean;
    let _: fmi2SetStringTYPE = fmi2SetString;
    let _: fmi2GetFMUstateTYPE = fmi2GetFMUstate;
    let _: fmi2SetFMUstateTYPE = fmi2SetFMUstate;
    let _: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate;
    let _: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize;
    let _: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate;
    let _: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate;
    let _: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative;
    let _: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives;
    let _: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives;
    let _: fmi2DoStepTYPE = fmi2DoStep;
    let _: fmi2GetStatusTYPE = fmi2GetStatus;
    let _: fmi2GetRealStatusTYPE = fmi2GetRealStatus;
    let _: fmi2GetIntegerStatusTYPE = fmi2GetIntegerStatus;
    let _: fmi2GetBooleanStatusTYPE = fmi2GetBooleanStatus;
    let _: fmi2GetStringStatusTYPE = fmi2GetStringStatus;
    []
};
