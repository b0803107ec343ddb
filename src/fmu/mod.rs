//! The FMI 2.0 co-simulation FMU around the law: the variable table, the model
//! description made from it, the instance state machine, the FMU state format,
//! the FMU's documentation, and the C ABI (the crate's only exported unsafe code).

pub mod abi;
pub mod description;
pub mod documentation;
pub mod instance;
pub mod state;
pub mod variables;

/// fmi2Status.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    pub fn from_code(code: i32) -> Option<Self> {
        [
            Status::Ok,
            Status::Warning,
            Status::Discard,
            Status::Error,
            Status::Fatal,
            Status::Pending,
        ]
        .into_iter()
        .find(|s| *s as i32 == code)
    }
}

/// The log categories the description declares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Error,
    Warning,
    Calls,
}

impl Category {
    pub const ALL: [Category; 3] = [Category::Error, Category::Warning, Category::Calls];

    pub fn name(self) -> &'static str {
        match self {
            Category::Error => "logStatusError",
            Category::Warning => "logStatusWarning",
            Category::Calls => "logCalls",
        }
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
