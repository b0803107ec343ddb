//! Loading an FMU's shared library and its FMI 2.0 functions; the logger
//! callback handed to it. The master's only unsafe code besides the calls in
//! [`super::Slave`].
#![allow(unsafe_code)]

use ftc_fmi2::*;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::os::unix::ffi::OsStrExt;
use std::path::Path;

extern "C" {
    /// src/logger.c
    fn ftc_master_logger(
        environment: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        format: fmi2String,
        ...
    );
}

/// The master's logger, as the FMU sees it.
pub fn logger() -> fmi2CallbackLogger {
    ftc_master_logger
}

/// Receives one formatted message; `data` is what [`LogEnvironment::data`] holds.
pub type LogSink = extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

/// The componentEnvironment the master passes: read by logger.c.
#[repr(C)]
pub struct LogEnvironment {
    pub sink: LogSink,
    pub data: *mut c_void,
}

/// A C string from the FMU, or "" for NULL.
///
/// # Safety
/// `text` is NULL or points to a NUL-terminated string.
pub unsafe fn lossy(text: *const c_char) -> String {
    if text.is_null() {
        String::new()
    } else {
        unsafe { CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned()
    }
}

macro_rules! functions {
    ($($field:ident: $type:ty = $symbol:literal,)*) => {
        /// Every FMI 2.0 co-simulation function of one shared library.
        pub struct Functions {
            $(pub $field: $type,)*
        }

        impl Functions {
            fn resolve(handle: *mut c_void, path: &Path) -> Result<Functions, String> {
                Ok(Functions {
                    $($field: {
                        let address = unsafe { libc::dlsym(handle, $symbol.as_ptr()) };
                        if address.is_null() {
                            return Err(format!("{} does not export {}", path.display(), $symbol.to_string_lossy()));
                        }
                        unsafe { std::mem::transmute::<*mut c_void, $type>(address) }
                    },)*
                })
            }
        }
    };
}

functions! {
    get_types_platform: fmi2GetTypesPlatformTYPE = c"fmi2GetTypesPlatform",
    get_version: fmi2GetVersionTYPE = c"fmi2GetVersion",
    set_debug_logging: fmi2SetDebugLoggingTYPE = c"fmi2SetDebugLogging",
    instantiate: fmi2InstantiateTYPE = c"fmi2Instantiate",
    free_instance: fmi2FreeInstanceTYPE = c"fmi2FreeInstance",
    setup_experiment: fmi2SetupExperimentTYPE = c"fmi2SetupExperiment",
    enter_initialization_mode: fmi2ComponentTYPE = c"fmi2EnterInitializationMode",
    exit_initialization_mode: fmi2ComponentTYPE = c"fmi2ExitInitializationMode",
    terminate: fmi2ComponentTYPE = c"fmi2Terminate",
    reset: fmi2ComponentTYPE = c"fmi2Reset",
    get_real: fmi2GetRealTYPE = c"fmi2GetReal",
    get_integer: fmi2GetIntegerTYPE = c"fmi2GetInteger",
    get_boolean: fmi2GetBooleanTYPE = c"fmi2GetBoolean",
    get_string: fmi2GetStringTYPE = c"fmi2GetString",
    set_real: fmi2SetRealTYPE = c"fmi2SetReal",
    set_integer: fmi2SetIntegerTYPE = c"fmi2SetInteger",
    set_boolean: fmi2SetBooleanTYPE = c"fmi2SetBoolean",
    set_string: fmi2SetStringTYPE = c"fmi2SetString",
    get_fmu_state: fmi2GetFMUstateTYPE = c"fmi2GetFMUstate",
    set_fmu_state: fmi2SetFMUstateTYPE = c"fmi2SetFMUstate",
    free_fmu_state: fmi2FreeFMUstateTYPE = c"fmi2FreeFMUstate",
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = c"fmi2SerializedFMUstateSize",
    serialize_fmu_state: fmi2SerializeFMUstateTYPE = c"fmi2SerializeFMUstate",
    deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = c"fmi2DeSerializeFMUstate",
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = c"fmi2GetDirectionalDerivative",
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = c"fmi2SetRealInputDerivatives",
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = c"fmi2GetRealOutputDerivatives",
    do_step: fmi2DoStepTYPE = c"fmi2DoStep",
    cancel_step: fmi2ComponentTYPE = c"fmi2CancelStep",
    get_status: fmi2GetStatusTYPE = c"fmi2GetStatus",
    get_real_status: fmi2GetRealStatusTYPE = c"fmi2GetRealStatus",
    get_integer_status: fmi2GetIntegerStatusTYPE = c"fmi2GetIntegerStatus",
    get_boolean_status: fmi2GetBooleanStatusTYPE = c"fmi2GetBooleanStatus",
    get_string_status: fmi2GetStringStatusTYPE = c"fmi2GetStringStatus",
}

/// A loaded shared library; closed when dropped.
pub struct Library {
    handle: *mut c_void,
    pub functions: Functions,
}

// The handle and the function pointers never change after loading, and the FMI
// functions take their instance as an argument: one library may be used from
// several threads, each instance from one thread at a time (`Slave` is neither
// Send nor Sync).
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

impl Library {
    pub fn open(path: &Path) -> Result<Library, String> {
        let c_path = CString::new(path.as_os_str().as_bytes())
            .map_err(|_| format!("{} has a NUL byte", path.display()))?;
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            return Err(format!("cannot load {}: {}", path.display(), unsafe {
                lossy(libc::dlerror())
            }));
        }
        match Functions::resolve(handle, path) {
            Ok(functions) => Ok(Library { handle, functions }),
            Err(e) => {
                unsafe { libc::dlclose(handle) };
                Err(e)
            }
        }
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        unsafe { libc::dlclose(self.handle) };
    }
}
