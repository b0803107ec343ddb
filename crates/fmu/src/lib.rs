//! The controller as an FMI 2.0 co-simulation FMU: the variable table, the model
//! description made from it, the instance state machine, the FMU state format,
//! and the C ABI (the crate's only unsafe code). Built as the FMU's shared
//! library; the packaging crate reads the variable table and the description.

//! Public for its users: the variable table, the description and the
//! parameters (the packaging and the tool read them), the exported C functions,
//! and the FMU state format and state names (conformance tests put an instance
//! in any state by restoring a relabelled serialized state).

pub mod abi;
pub mod description;
mod instance;
pub mod parameters;
pub mod state;
pub mod variables;

pub use ftc_fmi2::Status;
pub use instance::MachineState;

/// The log categories the description declares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Error,
    Warning,
    Calls,
}

impl Category {
    pub const ALL: [Category; 3] = [Category::Error, Category::Warning, Category::Calls];

    /// The name the description declares, as the logger callback receives it.
    pub fn c_name(self) -> &'static std::ffi::CStr {
        match self {
            Category::Error => c"logStatusError",
            Category::Warning => c"logStatusWarning",
            Category::Calls => c"logCalls",
        }
    }

    pub fn name(self) -> &'static str {
        self.c_name().to_str().unwrap_or_default()
    }

    pub fn description(self) -> &'static str {
        match self {
            Category::Error => {
                "refused calls and values: which variable, which value, what was expected"
            }
            Category::Warning => "calls accepted with a caveat",
            Category::Calls => "every FMI call and its status (debug logging)",
        }
    }

    /// Errors and warnings are logged unless turned off; calls only with debug logging.
    pub fn enabled_by_default(self, logging_on: bool) -> bool {
        match self {
            Category::Error | Category::Warning => true,
            Category::Calls => logging_on,
        }
    }
}
