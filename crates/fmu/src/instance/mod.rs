//! One FMU instance: the FMI 2.0 co-simulation state machine, validation of
//! every value a master passes, the law's steps and the FMU state. Safe Rust;
//! the C ABI layer only converts pointers to slices and calls in here.

mod fmu_state;
mod lifecycle;
mod machine;
mod values;

pub use fmu_state::{FmuStates, Snapshot};
pub use lifecycle::StatusValue;
pub use machine::{Function, MachineState};
pub use values::default_input;
use values::{consecutive_torques, contiguous_inputs, input_count, PackedVariable, NOT_AN_INPUT};

use super::parameters::Value;
use super::variables::{
    variables, Causality, InputKind, Location, OutputKind, ScalarType, Variable,
};
use super::{Category, Status};
use ftc_law::estimation::Differentiator;
use ftc_law::DivergenceWatch;
use ftc_law::{
    all_finite, Controller, ControllerState, InertiaEstimate, Measurement, Parameters, Source,
    StepReport,
};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Receives the instance's messages (the master's logger callback, in the FMU).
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
}

impl fmt::Display for FmiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

pub struct Instance {
    n: usize,
    variables: Vec<Variable>,
    access: Vec<PackedVariable>,
    /// For each value reference, its index in the input store, or `NOT_AN_INPUT`.
    input_index: Vec<u32>,
    /// The value reference of input store entry 0 when the inputs' references
    /// are consecutive in store order (the variable table makes them so).
    first_input_reference: Option<u32>,
    /// The value reference of `v[1]` when the torques' references are
    /// consecutive (the variable table makes them so).
    first_torque_reference: Option<u32>,
    logger: Option<Box<dyn Logger>>,
    logging: [bool; Category::ALL.len()],
    machine: MachineState,
    time: f64,
    parameters: Parameters,
    v_start: Vec<f64>,
    torque_limits: Vec<f64>,
    inputs: Vec<f64>,
    controller: Option<Controller>,
    acceleration_estimator: Option<Differentiator>,
    reference_estimator: Option<Differentiator>,
    /// `q'', q_d', q_d'', q_d'''` the law used in the last step, and the next step's.
    used: Vec<f64>,
    used_candidate: Vec<f64>,
    watch: DivergenceWatch,
}

impl Instance {
    /// A fresh instance for `n` joints (the FMU learns `n` from its package).
    pub fn new(n: usize, logger: Option<Box<dyn Logger>>, logging_on: bool) -> Self {
        let variables = variables(n);
        let access = variables
            .iter()
            .map(|v| PackedVariable {
                scalar_type: v.scalar_type,
                causality: v.causality,
                location: v.location,
            })
            .collect();
        let input_index: Vec<u32> = variables
            .iter()
            .map(|v| match v.location {
                Location::Input(index) => index as u32,
                _ => NOT_AN_INPUT,
            })
            .collect();
        let first_input_reference = contiguous_inputs(&input_index);
        let first_torque_reference = consecutive_torques(&variables, n);
        let mut instance = Instance {
            n,
            variables,
            access,
            input_index,
            first_input_reference,
            first_torque_reference,
            logger,
            logging: Category::ALL.map(|c| c.enabled_by_default(logging_on)),
            machine: MachineState::Instantiated,
            time: 0.0,
            parameters: Parameters::default(),
            v_start: Vec::new(),
            torque_limits: Vec::new(),
            inputs: Vec::new(),
            controller: None,
            acceleration_estimator: None,
            reference_estimator: None,
            used: Vec::new(),
            used_candidate: Vec::new(),
            watch: DivergenceWatch::default(),
        };
        instance.set_start_values();
        instance
    }

    fn set_start_values(&mut self) {
        let n = self.n;
        self.machine = MachineState::Instantiated;
        self.time = 0.0;
        self.parameters = Parameters::default();
        self.v_start = vec![0.0; n];
        self.torque_limits = vec![0.0; n];
        self.inputs = (0..input_count(n)).map(|i| default_input(n, i)).collect();
        self.controller = None;
        self.acceleration_estimator = None;
        self.reference_estimator = None;
        self.used = vec![0.0; 4 * n];
        self.used_candidate = vec![0.0; 4 * n];
        self.watch = DivergenceWatch::default();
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

    /// Logs the outcome of `function` and gives the status to return.
    #[inline]
    pub fn conclude(&mut self, function: Function, outcome: Result<Status, FmiError>) -> Status {
        match outcome {
            Ok(status) if !self.logs(Category::Calls) => status,
            outcome => self.conclude_with_log(function, outcome),
        }
    }

    #[cold]
    fn conclude_with_log(
        &mut self,
        function: Function,
        outcome: Result<Status, FmiError>,
    ) -> Status {
        match outcome {
            Ok(status) => {
                if self.logs(Category::Calls) {
                    self.log(
                        status,
                        Category::Calls,
                        &format!("{}: {:?}", function.name(), status),
                    );
                }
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

    /// Marks the instance unusable after an internal failure (a caught panic).
    pub fn enter_error_state(&mut self) {
        self.machine = MachineState::Error;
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
