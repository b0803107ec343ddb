//! What every instance carries besides its model: the state-machine state, the
//! master's logger and which categories it wants, and the refusal type.

use crate::machine::{Function, MachineState};
use ftc_fmi2::Status;
use std::fmt;

/// The log categories the descriptions declare.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Error,
    Warning,
    Events,
    Calls,
}

impl Category {
    pub const ALL: [Category; 4] = [
        Category::Error,
        Category::Warning,
        Category::Events,
        Category::Calls,
    ];

    /// The name the description declares, as the logger callback receives it.
    pub fn c_name(self) -> &'static std::ffi::CStr {
        match self {
            Category::Error => c"logStatusError",
            Category::Warning => c"logStatusWarning",
            Category::Events => c"logEvents",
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
            Category::Events => {
                "what the model works out while it runs, once and whenever it changes"
            }
            Category::Calls => "every FMI call and its status (debug logging)",
        }
    }

    /// Errors, warnings and events are logged unless turned off; calls only
    /// with debug logging.
    pub fn enabled_by_default(self, logging_on: bool) -> bool {
        match self {
            Category::Error | Category::Warning | Category::Events => true,
            Category::Calls => logging_on,
        }
    }
}

/// Receives an instance's messages (the master's logger callback, in an FMU).
pub trait Logger {
    fn log(&self, status: Status, category: Category, message: &str);
}

/// A refused call: the status to return and what to log.
#[derive(Debug, Clone, PartialEq)]
pub struct FmiError {
    pub status: Status,
    pub message: String,
}

impl FmiError {
    pub fn error(message: impl Into<String>) -> Self {
        FmiError {
            status: Status::Error,
            message: message.into(),
        }
    }

    pub fn discard(message: impl Into<String>) -> Self {
        FmiError {
            status: Status::Discard,
            message: message.into(),
        }
    }

    /// The refusal of a value reference that is none of an FMU's `count`
    /// variables (references 0 to `count - 1`).
    pub fn unknown_reference(value_reference: u32, count: usize) -> Self {
        FmiError::error(format!(
            "value reference {value_reference} is not a variable of this FMU (valid: 0 to {})",
            count.saturating_sub(1)
        ))
    }
}

impl fmt::Display for FmiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// An FMI function, as its log messages name it.
pub trait Call: Copy {
    fn name(self) -> &'static str;
}

impl Call for Function {
    fn name(self) -> &'static str {
        Function::name(self)
    }
}

/// The state-machine state and the logging of one instance.
pub struct Session {
    pub machine: MachineState,
    logger: Option<Box<dyn Logger>>,
    logging: [bool; Category::ALL.len()],
}

impl Session {
    pub fn new(logger: Option<Box<dyn Logger>>, logging_on: bool) -> Self {
        Session {
            machine: MachineState::Instantiated,
            logger,
            logging: Category::ALL.map(|c| c.enabled_by_default(logging_on)),
        }
    }

    pub fn log(&self, status: Status, category: Category, message: &str) {
        if let Some(logger) = &self.logger {
            if self.logging[category as usize] {
                logger.log(status, category, message);
            }
        }
    }

    pub fn logs(&self, category: Category) -> bool {
        self.logger.is_some() && self.logging[category as usize]
    }

    pub fn check_state(&self, function: Function) -> Result<(), FmiError> {
        if function.allowed_in(self.machine) {
            Ok(())
        } else {
            Err(FmiError::error(format!(
                "not allowed in state {:?} (illegal call sequence)",
                self.machine
            )))
        }
    }

    /// Logs the outcome of `function` and gives the status to return.
    #[inline]
    pub fn conclude(&mut self, function: impl Call, outcome: Result<Status, FmiError>) -> Status {
        match outcome {
            Ok(status) if !self.logs(Category::Calls) => status,
            outcome => self.conclude_with_log(function, outcome),
        }
    }

    #[cold]
    fn conclude_with_log(
        &mut self,
        function: impl Call,
        outcome: Result<Status, FmiError>,
    ) -> Status {
        match outcome {
            Ok(status) => {
                self.log(
                    status,
                    Category::Calls,
                    &format!("{}: {:?}", function.name(), status),
                );
                status
            }
            Err(error) => {
                let category = if error.status >= Status::Error {
                    Category::Error
                } else {
                    Category::Warning
                };
                self.log(
                    error.status,
                    category,
                    &format!("{}: {}", function.name(), error.message),
                );
                if error.status == Status::Fatal {
                    self.machine = MachineState::Fatal;
                }
                error.status
            }
        }
    }

    pub fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: &[&str],
    ) -> Result<(), FmiError> {
        let mut chosen = Vec::with_capacity(categories.len());
        for name in categories {
            let category = Category::ALL
                .into_iter()
                .find(|c| c.name() == *name)
                .ok_or_else(|| {
                    let known: Vec<&str> = Category::ALL.iter().map(|c| c.name()).collect();
                    FmiError::error(format!(
                        "unknown log category '{name}'; this FMU has {}",
                        known.join(", ")
                    ))
                })?;
            chosen.push(category);
        }
        if chosen.is_empty() {
            self.logging = [logging_on; Category::ALL.len()];
        } else {
            for category in chosen {
                self.logging[category as usize] = logging_on;
            }
        }
        Ok(())
    }
}
