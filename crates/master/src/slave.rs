//! One instance of a loaded FMU behind safe methods: each checks lengths, makes
//! the call, and turns a status above fmi2Warning into a [`CallError`] that
//! carries what the FMU logged during the call.
#![allow(unsafe_code)]

use super::ffi::{logger, lossy, LogEnvironment};
use super::Fmu;
use ftc_fmi2::Status;
use ftc_fmi2::*;
use std::ffi::{c_char, c_int, c_void, CString};
use std::fmt;
use std::sync::Mutex;

/// One message an FMU logged.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRecord {
    pub status: Status,
    pub category: String,
    pub message: String,
}

/// A call the FMU answered with fmi2Discard, fmi2Error or fmi2Fatal.
#[derive(Debug, Clone, PartialEq)]
pub struct CallError {
    pub function: &'static str,
    pub status: Status,
    /// What the FMU logged during the call.
    pub messages: Vec<String>,
}

impl fmt::Display for LogRecord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?} [{}] {}", self.status, self.category, self.message)
    }
}

impl fmt::Display for CallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} returned {:?}", self.function, self.status)?;
        if !self.messages.is_empty() {
            write!(f, ": {}", self.messages.join("; "))?;
        }
        Ok(())
    }
}

impl std::error::Error for CallError {}

/// What an instance has logged, filled by the log callbacks.
#[derive(Default)]
pub(crate) struct LogBook {
    records: Mutex<Vec<LogRecord>>,
}

impl LogBook {
    pub(crate) fn push(&self, record: LogRecord) {
        if let Ok(mut records) = self.records.lock() {
            records.push(record);
        }
    }

    pub(crate) fn records(&self) -> Vec<LogRecord> {
        self.records.lock().map(|r| r.clone()).unwrap_or_default()
    }

    pub(crate) fn len(&self) -> usize {
        self.records.lock().map(|r| r.len()).unwrap_or(0)
    }

    /// `Ok` for a status up to Warning; else the error of `function`, with
    /// the messages logged since there were `logged_before`.
    pub(crate) fn check(
        &self,
        function: &'static str,
        logged_before: usize,
        status: i32,
    ) -> Result<Status, CallError> {
        let status = Status::from_code(status).unwrap_or(Status::Fatal);
        if status <= Status::Warning {
            return Ok(status);
        }
        let messages = self
            .records
            .lock()
            .map(|r| {
                r.iter()
                    .skip(logged_before)
                    .map(|e| e.message.clone())
                    .collect()
            })
            .unwrap_or_default();
        Err(CallError {
            function,
            status,
            messages,
        })
    }
}

extern "C" fn record(
    data: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        let Some(book) = (unsafe { (data as *const LogBook).as_ref() }) else {
            return;
        };
        let entry = LogRecord {
            status: Status::from_code(status).unwrap_or(Status::Fatal),
            category: unsafe { lossy(category) },
            message: unsafe { lossy(message) },
        };
        book.push(entry);
    });
}

/// An instance of an FMU; freed when dropped.
pub struct Slave<'fmu> {
    fmu: &'fmu Fmu,
    component: fmi2Component,
    // The FMU may keep these pointers for its lifetime.
    _callbacks: Box<fmi2CallbackFunctions>,
    _environment: Box<LogEnvironment>,
    log: Box<LogBook>,
}

/// An FMU state taken from a slave; freed when dropped.
pub struct FmuState<'s, 'fmu> {
    slave: &'s Slave<'fmu>,
    pointer: fmi2FMUstate,
}

impl Drop for FmuState<'_, '_> {
    fn drop(&mut self) {
        let mut pointer = self.pointer;
        unsafe {
            (self.slave.fmu.library.functions.free_fmu_state)(self.slave.component, &mut pointer)
        };
    }
}

impl<'fmu> Slave<'fmu> {
    pub(super) fn instantiate(
        fmu: &'fmu Fmu,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Self, CallError> {
        let log = Box::new(LogBook::default());
        let mut environment = Box::new(LogEnvironment {
            sink: record,
            data: &*log as *const LogBook as *mut c_void,
        });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(logger()),
            allocateMemory: Some(libc_calloc),
            freeMemory: Some(libc_free),
            stepFinished: None,
            componentEnvironment: &mut *environment as *mut LogEnvironment
                as fmi2ComponentEnvironment,
        });
        let name = CString::new(instance_name).unwrap_or_default();
        let guid = CString::new(fmu.guid()).unwrap_or_default();
        let resources = CString::new(fmu.resource_uri()).unwrap_or_default();
        let component = unsafe {
            (fmu.library.functions.instantiate)(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        if component.is_null() {
            return Err(log
                .check("fmi2Instantiate", 0, Status::Error as i32)
                .expect_err("an error status is an error"));
        }
        Ok(Slave {
            fmu,
            component,
            _callbacks: callbacks,
            _environment: environment,
            log,
        })
    }

    /// Everything the FMU has logged so far.
    pub fn log(&self) -> Vec<LogRecord> {
        self.log.records()
    }

    fn log_len(&self) -> usize {
        self.log.len()
    }

    fn check(
        &self,
        function: &'static str,
        logged_before: usize,
        status: fmi2Status,
    ) -> Result<Status, CallError> {
        self.log.check(function, logged_before, status)
    }

    fn call(
        &self,
        function: &'static str,
        call: impl FnOnce(&crate::ffi::Functions, fmi2Component) -> fmi2Status,
    ) -> Result<Status, CallError> {
        let before = self.log_len();
        let status = call(&self.fmu.library.functions, self.component);
        self.check(function, before, status)
    }

    fn same_length(function: &'static str, a: usize, b: usize) -> Result<(), CallError> {
        if a == b {
            Ok(())
        } else {
            Err(CallError {
                function,
                status: Status::Error,
                messages: vec![format!("{a} value references but {b} values")],
            })
        }
    }

    pub fn set_debug_logging(
        &self,
        logging_on: bool,
        categories: &[&str],
    ) -> Result<Status, CallError> {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap_or_default())
            .collect();
        let pointers: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        self.call("fmi2SetDebugLogging", |f, c| unsafe {
            (f.set_debug_logging)(
                c,
                logging_on as fmi2Boolean,
                pointers.len(),
                pointers.as_ptr(),
            )
        })
    }

    pub fn setup_experiment(
        &self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Status, CallError> {
        self.call("fmi2SetupExperiment", |f, c| unsafe {
            (f.setup_experiment)(
                c,
                FMI2_FALSE,
                0.0,
                start_time,
                stop_time.is_some() as fmi2Boolean,
                stop_time.unwrap_or(0.0),
            )
        })
    }

    pub fn enter_initialization_mode(&self) -> Result<Status, CallError> {
        self.call("fmi2EnterInitializationMode", |f, c| unsafe {
            (f.enter_initialization_mode)(c)
        })
    }

    pub fn exit_initialization_mode(&self) -> Result<Status, CallError> {
        self.call("fmi2ExitInitializationMode", |f, c| unsafe {
            (f.exit_initialization_mode)(c)
        })
    }

    pub fn terminate(&self) -> Result<Status, CallError> {
        self.call("fmi2Terminate", |f, c| unsafe { (f.terminate)(c) })
    }

    pub fn reset(&self) -> Result<Status, CallError> {
        self.call("fmi2Reset", |f, c| unsafe { (f.reset)(c) })
    }

    pub fn cancel_step(&self) -> Result<Status, CallError> {
        self.call("fmi2CancelStep", |f, c| unsafe { (f.cancel_step)(c) })
    }

    pub fn get_real(&self, vr: &[u32], values: &mut [f64]) -> Result<Status, CallError> {
        Self::same_length("fmi2GetReal", vr.len(), values.len())?;
        self.call("fmi2GetReal", |f, c| unsafe {
            (f.get_real)(c, vr.as_ptr(), vr.len(), values.as_mut_ptr())
        })
    }

    pub fn get_integer(&self, vr: &[u32], values: &mut [i32]) -> Result<Status, CallError> {
        Self::same_length("fmi2GetInteger", vr.len(), values.len())?;
        self.call("fmi2GetInteger", |f, c| unsafe {
            (f.get_integer)(c, vr.as_ptr(), vr.len(), values.as_mut_ptr())
        })
    }

    pub fn get_boolean(&self, vr: &[u32], values: &mut [bool]) -> Result<Status, CallError> {
        Self::same_length("fmi2GetBoolean", vr.len(), values.len())?;
        let mut raw = vec![FMI2_FALSE; vr.len()];
        let status = self.call("fmi2GetBoolean", |f, c| unsafe {
            (f.get_boolean)(c, vr.as_ptr(), vr.len(), raw.as_mut_ptr())
        })?;
        for (value, raw) in values.iter_mut().zip(raw) {
            *value = raw != FMI2_FALSE;
        }
        Ok(status)
    }

    pub fn set_real(&self, vr: &[u32], values: &[f64]) -> Result<Status, CallError> {
        Self::same_length("fmi2SetReal", vr.len(), values.len())?;
        self.call("fmi2SetReal", |f, c| unsafe {
            (f.set_real)(c, vr.as_ptr(), vr.len(), values.as_ptr())
        })
    }

    pub fn set_integer(&self, vr: &[u32], values: &[i32]) -> Result<Status, CallError> {
        Self::same_length("fmi2SetInteger", vr.len(), values.len())?;
        self.call("fmi2SetInteger", |f, c| unsafe {
            (f.set_integer)(c, vr.as_ptr(), vr.len(), values.as_ptr())
        })
    }

    pub fn set_boolean(&self, vr: &[u32], values: &[bool]) -> Result<Status, CallError> {
        Self::same_length("fmi2SetBoolean", vr.len(), values.len())?;
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| b as fmi2Boolean).collect();
        self.call("fmi2SetBoolean", |f, c| unsafe {
            (f.set_boolean)(c, vr.as_ptr(), vr.len(), raw.as_ptr())
        })
    }

    pub fn set_real_input_derivatives(
        &self,
        vr: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<Status, CallError> {
        Self::same_length("fmi2SetRealInputDerivatives", vr.len(), values.len())?;
        Self::same_length("fmi2SetRealInputDerivatives", vr.len(), orders.len())?;
        self.call("fmi2SetRealInputDerivatives", |f, c| unsafe {
            (f.set_real_input_derivatives)(
                c,
                vr.as_ptr(),
                vr.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        })
    }

    pub fn get_real_output_derivatives(
        &self,
        vr: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<Status, CallError> {
        Self::same_length("fmi2GetRealOutputDerivatives", vr.len(), values.len())?;
        Self::same_length("fmi2GetRealOutputDerivatives", vr.len(), orders.len())?;
        self.call("fmi2GetRealOutputDerivatives", |f, c| unsafe {
            (f.get_real_output_derivatives)(
                c,
                vr.as_ptr(),
                vr.len(),
                orders.as_ptr(),
                values.as_mut_ptr(),
            )
        })
    }

    pub fn do_step(
        &self,
        current_communication_point: f64,
        communication_step_size: f64,
    ) -> Result<Status, CallError> {
        self.call("fmi2DoStep", |f, c| unsafe {
            (f.do_step)(
                c,
                current_communication_point,
                communication_step_size,
                FMI2_TRUE,
            )
        })
    }

    pub fn last_successful_time(&self) -> Result<f64, CallError> {
        let mut time = f64::NAN;
        self.call("fmi2GetRealStatus", |f, c| unsafe {
            (f.get_real_status)(c, 2, &mut time)
        })?;
        Ok(time)
    }

    pub fn get_state(&self) -> Result<FmuState<'_, 'fmu>, CallError> {
        let mut pointer: fmi2FMUstate = std::ptr::null_mut();
        self.call("fmi2GetFMUstate", |f, c| unsafe {
            (f.get_fmu_state)(c, &mut pointer)
        })?;
        Ok(FmuState {
            slave: self,
            pointer,
        })
    }

    /// Overwrites `state` with the current one (the FMU may reuse its memory).
    pub fn update_state(&self, state: &mut FmuState<'_, 'fmu>) -> Result<Status, CallError> {
        self.call("fmi2GetFMUstate", |f, c| unsafe {
            (f.get_fmu_state)(c, &mut state.pointer)
        })
    }

    pub fn set_state(&self, state: &FmuState<'_, 'fmu>) -> Result<Status, CallError> {
        self.call("fmi2SetFMUstate", |f, c| unsafe {
            (f.set_fmu_state)(c, state.pointer)
        })
    }

    pub fn serialize_state(&self, state: &FmuState<'_, 'fmu>) -> Result<Vec<u8>, CallError> {
        let mut size = 0usize;
        self.call("fmi2SerializedFMUstateSize", |f, c| unsafe {
            (f.serialized_fmu_state_size)(c, state.pointer, &mut size)
        })?;
        let mut bytes = vec![0u8; size];
        self.call("fmi2SerializeFMUstate", |f, c| unsafe {
            (f.serialize_fmu_state)(c, state.pointer, bytes.as_mut_ptr() as *mut fmi2Byte, size)
        })?;
        Ok(bytes)
    }

    pub fn deserialize_state(&self, bytes: &[u8]) -> Result<FmuState<'_, 'fmu>, CallError> {
        let mut pointer: fmi2FMUstate = std::ptr::null_mut();
        self.call("fmi2DeSerializeFMUstate", |f, c| unsafe {
            (f.deserialize_fmu_state)(
                c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut pointer,
            )
        })?;
        Ok(FmuState {
            slave: self,
            pointer,
        })
    }

    /// The raw component, for use with [`Fmu::functions`].
    /// The FMU this is an instance of.
    pub fn fmu(&self) -> &'fmu Fmu {
        self.fmu
    }

    pub fn component(&self) -> fmi2Component {
        self.component
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.library.functions.free_instance)(self.component) };
    }
}

unsafe extern "C" fn libc_calloc(count: usize, size: usize) -> *mut c_void {
    unsafe { libc::calloc(count, size) }
}

unsafe extern "C" fn libc_free(pointer: *mut c_void) {
    unsafe { libc::free(pointer) }
}
