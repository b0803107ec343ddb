//! One FMU instance: the FMI 2.0 co-simulation state machine, validation of
//! every value a master passes, the law's steps and the FMU state. Safe Rust;
//! the C ABI layer only converts pointers to slices and calls in here.

use super::variables::{variables, Causality, InputKind, OutputKind, ScalarType, Slot, Variable};
use super::{Category, Status};
use ftc_law::estimation::Differentiator;
use ftc_law::{
    all_finite, Controller, ControllerState, InertiaEstimate, Measurement, Parameters, Source,
    StepReport, Value,
};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Receives the instance's messages (the master's logger callback, in the FMU).
pub trait Logger {
    fn log(&self, status: Status, category: Category, message: &str);
}

/// The states of the FMI 2.0 co-simulation state machine that this FMU can be
/// in (its `fmi2DoStep` is synchronous, so it is never "step in progress").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl MachineState {
    pub const ALL: [MachineState; 8] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepFailed,
        MachineState::StepCanceled,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::Fatal,
    ];
}

/// The FMI functions whose calling sequence the state machine governs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Function {
    pub const ALL: [Function; 30] = [
        Function::SetDebugLogging,
        Function::SetupExperiment,
        Function::EnterInitializationMode,
        Function::ExitInitializationMode,
        Function::Terminate,
        Function::Reset,
        Function::GetReal,
        Function::GetInteger,
        Function::GetBoolean,
        Function::GetString,
        Function::SetReal,
        Function::SetInteger,
        Function::SetBoolean,
        Function::SetString,
        Function::GetFMUstate,
        Function::SetFMUstate,
        Function::FreeFMUstate,
        Function::SerializedFMUstateSize,
        Function::SerializeFMUstate,
        Function::DeSerializeFMUstate,
        Function::GetDirectionalDerivative,
        Function::SetRealInputDerivatives,
        Function::GetRealOutputDerivatives,
        Function::DoStep,
        Function::CancelStep,
        Function::GetStatus,
        Function::GetRealStatus,
        Function::GetIntegerStatus,
        Function::GetBooleanStatus,
        Function::GetStringStatus,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Function::SetDebugLogging => "fmi2SetDebugLogging",
            Function::SetupExperiment => "fmi2SetupExperiment",
            Function::EnterInitializationMode => "fmi2EnterInitializationMode",
            Function::ExitInitializationMode => "fmi2ExitInitializationMode",
            Function::Terminate => "fmi2Terminate",
            Function::Reset => "fmi2Reset",
            Function::GetReal => "fmi2GetReal",
            Function::GetInteger => "fmi2GetInteger",
            Function::GetBoolean => "fmi2GetBoolean",
            Function::GetString => "fmi2GetString",
            Function::SetReal => "fmi2SetReal",
            Function::SetInteger => "fmi2SetInteger",
            Function::SetBoolean => "fmi2SetBoolean",
            Function::SetString => "fmi2SetString",
            Function::GetFMUstate => "fmi2GetFMUstate",
            Function::SetFMUstate => "fmi2SetFMUstate",
            Function::FreeFMUstate => "fmi2FreeFMUstate",
            Function::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Function::SerializeFMUstate => "fmi2SerializeFMUstate",
            Function::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Function::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Function::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Function::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Function::DoStep => "fmi2DoStep",
            Function::CancelStep => "fmi2CancelStep",
            Function::GetStatus => "fmi2GetStatus",
            Function::GetRealStatus => "fmi2GetRealStatus",
            Function::GetIntegerStatus => "fmi2GetIntegerStatus",
            Function::GetBooleanStatus => "fmi2GetBooleanStatus",
            Function::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The states in which the FMI 2.0 standard's co-simulation state machine
    /// allows this call.
    pub fn allowed_in(self, state: MachineState) -> bool {
        use MachineState::*;
        let everywhere_but_fatal = !matches!(state, Fatal);
        match self {
            Function::SetDebugLogging | Function::Reset => everywhere_but_fatal,
            Function::GetFMUstate
            | Function::SetFMUstate
            | Function::FreeFMUstate
            | Function::SerializedFMUstateSize
            | Function::SerializeFMUstate
            | Function::DeSerializeFMUstate => everywhere_but_fatal,
            Function::SetupExperiment | Function::EnterInitializationMode => state == Instantiated,
            Function::ExitInitializationMode => state == InitializationMode,
            Function::Terminate => matches!(state, StepComplete | StepFailed),
            Function::GetReal
            | Function::GetInteger
            | Function::GetBoolean
            | Function::GetString
            | Function::GetDirectionalDerivative => {
                matches!(
                    state,
                    InitializationMode
                        | StepComplete
                        | StepFailed
                        | StepCanceled
                        | Terminated
                        | Error
                )
            }
            Function::SetReal
            | Function::SetInteger
            | Function::SetBoolean
            | Function::SetString
            | Function::SetRealInputDerivatives => {
                matches!(state, Instantiated | InitializationMode | StepComplete)
            }
            Function::GetRealOutputDerivatives => {
                matches!(
                    state,
                    StepComplete | StepFailed | StepCanceled | Terminated | Error
                )
            }
            Function::DoStep => state == StepComplete,
            Function::CancelStep => false,
            Function::GetStatus
            | Function::GetRealStatus
            | Function::GetIntegerStatus
            | Function::GetBooleanStatus
            | Function::GetStringStatus => matches!(state, StepComplete | StepFailed | Terminated),
        }
    }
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

/// The FMI status kinds of `fmi2GetXXXStatus`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
}

impl StatusKind {
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(StatusKind::DoStepStatus),
            1 => Some(StatusKind::PendingStatus),
            2 => Some(StatusKind::LastSuccessfulTime),
            3 => Some(StatusKind::Terminated),
            _ => None,
        }
    }
}

/// Everything a rollback restores: the FMU state of `fmi2GetFMUstate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub dof: usize,
    pub machine: MachineState,
    pub time: f64,
    pub parameters: Parameters,
    pub v_start: Vec<f64>,
    pub torque_limits: Vec<f64>,
    pub inputs: Vec<f64>,
    pub law: Option<(ControllerState, StepReport)>,
    pub acceleration_estimator: Option<Differentiator>,
    pub reference_estimator: Option<Differentiator>,
    pub used: Vec<f64>,
}

/// The start value of the flat input `index` for `n` joints: 0, but the
/// identity for `M_hat`.
pub fn default_input(n: usize, index: usize) -> f64 {
    let m_hat = InputKind::MHat.offset(n);
    match index.checked_sub(m_hat) {
        Some(k) if k % n == k / n => 1.0,
        _ => 0.0,
    }
}

const NOT_AN_INPUT: u32 = u32::MAX;

/// `Some(r)` if input store entry `k` has value reference `r + k` for every `k`.
fn contiguous_inputs(input_index: &[u32]) -> Option<u32> {
    let first = input_index.iter().position(|&i| i == 0)? as u32;
    let inputs = input_index.iter().filter(|&&i| i != NOT_AN_INPUT).count();
    (0..inputs as u32)
        .all(|k| input_index.get((first + k) as usize) == Some(&k))
        .then_some(first)
}

/// The range of a store of `len` values that `value_references` address, if
/// they are consecutive and the store's entry 0 has reference `first_of_store`.
fn consecutive_run(
    value_references: &[u32],
    first_of_store: u32,
    len: usize,
) -> Option<std::ops::Range<usize>> {
    let (&first, count) = (value_references.first()?, value_references.len());
    let start = first.checked_sub(first_of_store)? as usize;
    let end = start.checked_add(count).filter(|&end| end <= len)?;
    // Within the store, so `first + k` does not overflow. Folded without an
    // early exit, so that the check runs in SIMD lanes.
    let consecutive = value_references
        .iter()
        .zip(first..)
        .fold(true, |consecutive, (&vr, expected)| {
            consecutive & (vr == expected)
        });
    consecutive.then_some(start..end)
}

/// The value reference of `v[1]` when those of `v[1..n]` are consecutive.
fn consecutive_torques(variables: &[Variable], n: usize) -> Option<u32> {
    let first = variables
        .iter()
        .position(|v| v.slot == Slot::Output(OutputKind::V, 0))?;
    (0..n)
        .all(|i| {
            variables
                .get(first + i)
                .is_some_and(|v| v.slot == Slot::Output(OutputKind::V, i))
        })
        .then_some(first as u32)
}

fn input_count(n: usize) -> usize {
    InputKind::MHat.offset(n) + InputKind::MHat.len(n)
}

/// What the hot paths need of a variable, packed (the full [`Variable`] is read
/// only to word error messages).
#[derive(Debug, Clone, Copy)]
struct Access {
    scalar_type: ScalarType,
    causality: Causality,
    slot: Slot,
}

pub struct Instance {
    name: String,
    n: usize,
    variables: Vec<Variable>,
    access: Vec<Access>,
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
}

impl Instance {
    /// A fresh instance for `n` joints (the FMU learns `n` from its package).
    pub fn new(name: &str, n: usize, logger: Option<Box<dyn Logger>>, logging_on: bool) -> Self {
        let variables = variables(n);
        let access = variables
            .iter()
            .map(|v| Access {
                scalar_type: v.scalar_type,
                causality: v.causality,
                slot: v.slot,
            })
            .collect();
        let input_index: Vec<u32> = variables
            .iter()
            .map(|v| match v.slot {
                Slot::Input(index) => index as u32,
                _ => NOT_AN_INPUT,
            })
            .collect();
        let first_input_reference = contiguous_inputs(&input_index);
        let first_torque_reference = consecutive_torques(&variables, n);
        let mut instance = Instance {
            name: name.to_string(),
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
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn dof(&self) -> usize {
        self.n
    }

    pub fn machine_state(&self) -> MachineState {
        self.machine
    }

    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    pub fn time(&self) -> f64 {
        self.time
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
        self.check_state(Function::SetDebugLogging)?;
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

    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), FmiError> {
        self.check_state(Function::SetupExperiment)?;
        if !start_time.is_finite() {
            return Err(FmiError::error(format!(
                "startTime = {start_time}: must be a finite number"
            )));
        }
        self.time = start_time;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.check_state(Function::EnterInitializationMode)?;
        self.machine = MachineState::InitializationMode;
        Ok(())
    }

    /// Checks the parameters as a whole and starts the law at `v = v_start`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.check_state(Function::ExitInitializationMode)?;
        let again = |e: ftc_law::ParameterError| {
            FmiError::error(format!(
                "{e}; correct it and call fmi2ExitInitializationMode again"
            ))
        };
        let mut controller = Controller::new(&self.parameters, &self.v_start).map_err(again)?;
        controller
            .set_torque_limits(&self.torque_limits)
            .map_err(again)?;
        let (acceleration_estimator, reference_estimator) = self.estimators()?;
        self.acceleration_estimator = acceleration_estimator;
        self.reference_estimator = reference_estimator;
        self.controller = Some(controller);
        self.machine = MachineState::StepComplete;
        Ok(())
    }

    /// The differentiators the parameters ask for: order 1 on `q'` (its
    /// derivative is `q''`; `q'''` jumps every step, so no higher order is exact),
    /// order 4 on `q_d` (its derivatives 1 to 3).
    fn estimators(&self) -> Result<(Option<Differentiator>, Option<Differentiator>), FmiError> {
        let e = &self.parameters.estimation;
        let build = |source: Source, order: usize, lipschitz: f64| match source {
            Source::Input => Ok(None),
            Source::Estimated => Differentiator::new(order, lipschitz, self.n)
                .map(Some)
                .map_err(FmiError::error),
        };
        Ok((
            build(e.acceleration, 1, e.lipschitz_acceleration)?,
            build(e.reference, 4, e.lipschitz_reference)?,
        ))
    }

    pub fn terminate(&mut self) -> Result<(), FmiError> {
        self.check_state(Function::Terminate)?;
        self.machine = MachineState::Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> Result<(), FmiError> {
        self.check_state(Function::Reset)?;
        self.set_start_values();
        Ok(())
    }

    fn unknown(&self, value_reference: u32) -> FmiError {
        FmiError::error(format!(
            "value reference {value_reference} is not a variable of this FMU (valid: 0 to {})",
            self.variables.len() - 1
        ))
    }

    fn variable(&self, value_reference: u32) -> Result<&Variable, FmiError> {
        self.variables
            .get(value_reference as usize)
            .ok_or_else(|| self.unknown(value_reference))
    }

    #[inline]
    fn typed_access(&self, value_reference: u32, expected: ScalarType) -> Result<Access, FmiError> {
        match self.access.get(value_reference as usize) {
            Some(access) if access.scalar_type == expected => Ok(*access),
            _ => Err(self.type_refusal(value_reference, expected)),
        }
    }

    #[cold]
    fn type_refusal(&self, value_reference: u32, expected: ScalarType) -> FmiError {
        match self.access.get(value_reference as usize) {
            None => self.unknown(value_reference),
            Some(access) => FmiError::error(format!(
                "{} (value reference {value_reference}) is {:?}, not {expected:?}",
                self.variables[value_reference as usize].name, access.scalar_type
            )),
        }
    }

    /// The torque output now: the law's, or `v_start` before the law is built.
    fn torque(&self) -> &[f64] {
        self.controller
            .as_ref()
            .map_or(&self.v_start, |c| c.torque())
    }

    // Inlined into the getters' loops: returned by value from a call, the
    // `Value` makes a round trip through memory for every reference.
    #[inline(always)]
    fn read(&self, slot: Slot) -> Value {
        match slot {
            Slot::Parameter(field) => self.parameters.get(field),
            Slot::TorqueStart(i) => Value::Real(self.v_start[i]),
            Slot::TorqueLimit(i) => Value::Real(self.torque_limits[i]),
            Slot::Output(OutputKind::Saturated, _) => Value::Integer(
                self.controller
                    .as_ref()
                    .map_or(0, |c| c.report().saturated as i32),
            ),
            Slot::Input(index) => Value::Real(self.inputs[index]),
            Slot::Mu => Value::Real(self.parameters.mu()),
            Slot::Rho => Value::Real(self.parameters.rho()),
            Slot::Output(OutputKind::V, i) => Value::Real(self.torque()[i]),
            Slot::Output(kind, i) => Value::Real(match &self.controller {
                None => 0.0,
                Some(controller) => {
                    let report = controller.report();
                    match kind {
                        OutputKind::E => report.e[i],
                        OutputKind::S => report.s[i],
                        OutputKind::ENorm => report.e_norm,
                        OutputKind::Kappa => report.kappa,
                        OutputKind::V | OutputKind::Saturated => unreachable!("read above"),
                        OutputKind::QddotUsed
                        | OutputKind::QDDotUsed
                        | OutputKind::QDDdotUsed
                        | OutputKind::QDDddotUsed => {
                            let block = kind.used_block().expect("a *_used output");
                            self.used[block * self.n + i]
                        }
                    }
                }
            }),
        }
    }

    /// Reads each reference in turn; at the first bad one it stops with an error
    /// (the standard leaves `values` undefined then).
    fn get_values<T>(
        &self,
        function: Function,
        expected: ScalarType,
        value_references: &[u32],
        values: &mut [T],
        typed: impl Fn(Value) -> Option<T>,
    ) -> Result<(), FmiError> {
        self.check_state(function)?;
        for (&vr, value) in value_references.iter().zip(values.iter_mut()) {
            let access = self.typed_access(vr, expected)?;
            if let Some(x) = typed(self.read(access.slot)) {
                *value = x;
            }
        }
        Ok(())
    }

    pub fn get_real(&self, value_references: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        // Most masters read the n torques, in order, every step: that is one copy.
        if let Some(joints) = self
            .first_torque_reference
            .and_then(|first| consecutive_run(value_references, first, self.n))
        {
            self.check_state(Function::GetReal)?;
            values.copy_from_slice(&self.torque()[joints]);
            return Ok(());
        }
        self.get_values(
            Function::GetReal,
            ScalarType::Real,
            value_references,
            values,
            |v| match v {
                Value::Real(x) => Some(x),
                Value::Integer(_) => None,
            },
        )
    }

    pub fn get_integer(
        &self,
        value_references: &[u32],
        values: &mut [i32],
    ) -> Result<(), FmiError> {
        self.get_values(
            Function::GetInteger,
            ScalarType::Integer,
            value_references,
            values,
            |v| match v {
                Value::Integer(i) => Some(i),
                Value::Real(_) => None,
            },
        )
    }

    /// This FMU has no Boolean or String variables: any value reference is refused.
    pub fn refuse_untyped(
        &self,
        function: Function,
        value_references: &[u32],
    ) -> Result<(), FmiError> {
        self.check_state(function)?;
        match value_references.first() {
            None => Ok(()),
            Some(&vr) => {
                let kind = if matches!(function, Function::GetBoolean | Function::SetBoolean) {
                    "Boolean"
                } else {
                    "String"
                };
                let variable = self.variable(vr)?;
                Err(FmiError::error(format!(
                    "{} (value reference {vr}) is {:?}; this FMU has no {kind} variables",
                    variable.name, variable.scalar_type
                )))
            }
        }
    }

    fn check_settable(&self, value_reference: u32, access: Access) -> Result<(), FmiError> {
        let name = || &self.variables[value_reference as usize].name;
        match access.causality {
            Causality::Output => Err(FmiError::error(format!("{} is an output: it cannot be set", name()))),
            Causality::CalculatedParameter => Err(FmiError::error(format!(
                "{} is a calculated parameter: it cannot be set",
                name()
            ))),
            Causality::Parameter
                if !matches!(self.machine, MachineState::Instantiated | MachineState::InitializationMode) =>
            {
                Err(FmiError::error(format!(
                    "{} is a fixed parameter: set it before fmi2ExitInitializationMode (or after fmi2Reset)",
                    name()
                )))
            }
            Causality::Parameter | Causality::Input => Ok(()),
        }
    }

    /// All or nothing: every value is checked before any is stored.
    /// `value_at(k)` is the value for `value_references[k]`.
    fn set_values(
        &mut self,
        value_references: &[u32],
        value_at: impl Fn(usize) -> Value,
        expected: ScalarType,
    ) -> Result<(), FmiError> {
        let mut sets_parameters = false;
        for (k, &vr) in value_references.iter().enumerate() {
            let access = self.typed_access(vr, expected)?;
            self.check_settable(vr, access)?;
            match (access.slot, value_at(k)) {
                (Slot::Parameter(_), _) => sets_parameters = true,
                (Slot::TorqueLimit(_), Value::Real(x)) if x < 0.0 => {
                    return Err(FmiError::error(format!(
                        "{} = {x}: must be >= 0 (0: no limit)",
                        self.variables[vr as usize].name
                    )))
                }
                (_, Value::Real(x)) if !x.is_finite() => {
                    return Err(FmiError::error(format!(
                        "{} = {x}: must be a finite number",
                        self.variables[vr as usize].name
                    )))
                }
                _ => {}
            }
        }
        if sets_parameters {
            let mut parameters = self.parameters.clone();
            for (k, &vr) in value_references.iter().enumerate() {
                if let Slot::Parameter(field) = self.access[vr as usize].slot {
                    parameters
                        .set(field, value_at(k))
                        .map_err(|e| FmiError::error(e.to_string()))?;
                }
            }
            self.parameters = parameters;
        }
        for (k, &vr) in value_references.iter().enumerate() {
            match (self.access[vr as usize].slot, value_at(k)) {
                (Slot::TorqueStart(i), Value::Real(x)) => self.v_start[i] = x,
                (Slot::TorqueLimit(i), Value::Real(x)) => self.torque_limits[i] = x,
                (Slot::Input(index), Value::Real(x)) => self.inputs[index] = x,
                _ => {}
            }
        }
        Ok(())
    }

    pub fn set_real(&mut self, value_references: &[u32], values: &[f64]) -> Result<(), FmiError> {
        self.check_state(Function::SetReal)?;
        // The per-step batch holds finite inputs only: check and store without the
        // general path; anything else (or any refusal) takes the general path.
        // Most masters pass the same run of consecutive input references every
        // step: that is one copy.
        if let Some(store) = self.consecutive_inputs(value_references) {
            if all_finite(values) {
                self.inputs[store].copy_from_slice(&values[..value_references.len()]);
                return Ok(());
            }
        }
        let input_index = &self.input_index;
        let plain_inputs = value_references
            .iter()
            .zip(values)
            .fold(true, |plain, (&vr, x)| {
                let is_input = input_index
                    .get(vr as usize)
                    .is_some_and(|&index| index != NOT_AN_INPUT);
                plain & is_input & x.is_finite()
            });
        if plain_inputs {
            for (&vr, &x) in value_references.iter().zip(values) {
                self.inputs[input_index[vr as usize] as usize] = x;
            }
            return Ok(());
        }
        self.set_values(
            value_references,
            |k| Value::Real(values[k]),
            ScalarType::Real,
        )
    }

    /// The input store range that `value_references` address, if they are
    /// consecutive input references.
    fn consecutive_inputs(&self, value_references: &[u32]) -> Option<std::ops::Range<usize>> {
        consecutive_run(
            value_references,
            self.first_input_reference?,
            self.inputs.len(),
        )
    }

    pub fn set_integer(
        &mut self,
        value_references: &[u32],
        values: &[i32],
    ) -> Result<(), FmiError> {
        self.check_state(Function::SetInteger)?;
        self.set_values(
            value_references,
            |k| Value::Integer(values[k]),
            ScalarType::Integer,
        )
    }

    /// `fmi2SetRealInputDerivatives`: checked, then ignored, since the law holds
    /// its inputs over a step (canInterpolateInputs = false); says so with a warning.
    pub fn set_real_input_derivatives(
        &mut self,
        value_references: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<Status, FmiError> {
        self.check_state(Function::SetRealInputDerivatives)?;
        for ((&vr, &order), &value) in value_references.iter().zip(orders).zip(values) {
            self.typed_access(vr, ScalarType::Real)?;
            let variable = &self.variables[vr as usize];
            if variable.causality != Causality::Input {
                return Err(FmiError::error(format!(
                    "{} is not an input",
                    variable.name
                )));
            }
            if order < 1 {
                return Err(FmiError::error(format!(
                    "order = {order} for {}: must be >= 1",
                    variable.name
                )));
            }
            if !value.is_finite() {
                return Err(FmiError::error(format!(
                    "derivative of {} = {value}: must be a finite number",
                    variable.name
                )));
            }
        }
        if !value_references.is_empty() {
            self.log(
                Status::Warning,
                Category::Warning,
                "fmi2SetRealInputDerivatives: ignored; inputs are held constant over a step (canInterpolateInputs = false)",
            );
            return Ok(Status::Warning);
        }
        Ok(Status::Ok)
    }

    /// `dv/dt` over the last step (0 before the first): `v` is linear in each step.
    pub fn get_real_output_derivatives(
        &self,
        value_references: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), FmiError> {
        self.check_state(Function::GetRealOutputDerivatives)?;
        for (&vr, &order) in value_references.iter().zip(orders) {
            self.typed_access(vr, ScalarType::Real)?;
            let variable = &self.variables[vr as usize];
            if !matches!(variable.slot, Slot::Output(OutputKind::V, _)) {
                return Err(FmiError::error(format!(
                    "{} has no output derivative; only v[i] has (maxOutputDerivativeOrder = 1)",
                    variable.name
                )));
            }
            if order != 1 {
                return Err(FmiError::error(format!(
                    "order = {order} for {}: only order 1 is provided (maxOutputDerivativeOrder = 1)",
                    variable.name
                )));
            }
        }
        for (&vr, value) in value_references.iter().zip(values.iter_mut()) {
            if let Slot::Output(OutputKind::V, i) = self.access[vr as usize].slot {
                *value = self.controller.as_ref().map_or(0.0, |c| c.report().vdot[i]);
            }
        }
        Ok(())
    }

    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
    ) -> Result<(), FmiError> {
        self.check_state(Function::DoStep)?;
        let (t, h) = (current_communication_point, communication_step_size);
        if !(h.is_finite() && h > 0.0) {
            return Err(FmiError::error(format!(
                "communicationStepSize = {h}: must be a finite number > 0"
            )));
        }
        let tolerance = 1e-9 * (1.0 + self.time.abs()) + 1e-6 * h;
        if !t.is_finite() || (t - self.time).abs() > tolerance {
            return Err(FmiError::error(format!(
                "currentCommunicationPoint = {t}: the FMU is at t = {} (restore an FMU state to go back)",
                self.time
            )));
        }
        let n = self.n;
        let inputs = &self.inputs;
        let input = |kind: InputKind| &inputs[kind.offset(n)..kind.offset(n) + kind.len(n)];
        // What the law uses: the inputs, or the differentiators' estimates at t.
        let used = &mut self.used_candidate;
        let (used_acceleration, used_reference) = used.split_at_mut(n);
        match &self.acceleration_estimator {
            Some(estimator) => estimator.estimates_into(1, used_acceleration),
            None => used_acceleration.copy_from_slice(input(InputKind::Qddot)),
        }
        match &self.reference_estimator {
            Some(estimator) => {
                for (derivative, block) in (1..=3).zip(used_reference.chunks_exact_mut(n)) {
                    estimator.estimates_into(derivative, block);
                }
            }
            // q_d', q_d'', q_d''' follow each other in the input store: one copy.
            None => {
                let start = InputKind::QDDot.offset(n);
                used_reference.copy_from_slice(&inputs[start..start + 3 * n]);
            }
        }
        let measurement = Measurement {
            t,
            q: input(InputKind::Q),
            qdot: input(InputKind::Qdot),
            qddot: &used[..n],
            q_d: input(InputKind::QD),
            q_d_dot: &used[n..2 * n],
            q_d_ddot: &used[2 * n..3 * n],
            q_d_dddot: &used[3 * n..],
            f_hat: input(InputKind::FHat),
            m_hat: (self.parameters.inertia_estimate == InertiaEstimate::Model)
                .then(|| input(InputKind::MHat)),
        };
        let controller = self.controller.as_mut().expect(
            "StepComplete is reached only through fmi2ExitInitializationMode, which builds the law",
        );
        controller
            .step(&measurement, h)
            .map_err(|e| FmiError::error(format!("at t = {t}: {e}")))?;
        if let Some(estimator) = &mut self.acceleration_estimator {
            estimator.advance(input(InputKind::Qdot), h);
        }
        if let Some(estimator) = &mut self.reference_estimator {
            estimator.advance(input(InputKind::QD), h);
        }
        std::mem::swap(&mut self.used, &mut self.used_candidate);
        self.time = t + h;
        Ok(())
    }

    pub fn get_status(&self, function: Function, kind: i32) -> Result<StatusValue, FmiError> {
        self.check_state(function)?;
        let kind = StatusKind::from_code(kind).ok_or_else(|| {
            FmiError::error(format!(
                "status kind {kind} is not an fmi2StatusKind (0 to 3)"
            ))
        })?;
        match (function, kind) {
            (Function::GetStatus, StatusKind::DoStepStatus) => Ok(StatusValue::Status(Status::Ok)),
            (Function::GetRealStatus, StatusKind::LastSuccessfulTime) => {
                Ok(StatusValue::Real(self.time))
            }
            (Function::GetBooleanStatus, StatusKind::Terminated) => Ok(StatusValue::Boolean(false)),
            (function, kind) => Err(FmiError::discard(format!(
                "{kind:?} is not provided by {} (fmi2DoStep completes synchronously)",
                function.name()
            ))),
        }
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            dof: self.n,
            machine: self.machine,
            time: self.time,
            parameters: self.parameters.clone(),
            v_start: self.v_start.clone(),
            torque_limits: self.torque_limits.clone(),
            inputs: self.inputs.clone(),
            law: self
                .controller
                .as_ref()
                .map(|c| (c.state().clone(), c.report().clone())),
            acceleration_estimator: self.acceleration_estimator.clone(),
            reference_estimator: self.reference_estimator.clone(),
            used: self.used.clone(),
        }
    }

    /// Checks a snapshot against this instance before anything is changed.
    pub fn validate(&self, snapshot: &Snapshot) -> Result<(), FmiError> {
        let n = self.n;
        let refuse = |what: String| Err(FmiError::error(format!("FMU state refused: {what}")));
        if snapshot.dof != n {
            return refuse(format!(
                "it is for {} joints, this instance has {n}",
                snapshot.dof
            ));
        }
        if snapshot.v_start.len() != n
            || snapshot.torque_limits.len() != n
            || snapshot.used.len() != 4 * n
            || snapshot.inputs.len() != input_count(n)
        {
            return refuse("its vectors have the wrong lengths".into());
        }
        let stepping = matches!(
            snapshot.machine,
            MachineState::StepComplete
                | MachineState::StepFailed
                | MachineState::StepCanceled
                | MachineState::Terminated
        );
        let before_initialization = matches!(
            snapshot.machine,
            MachineState::Instantiated | MachineState::InitializationMode
        );
        if (stepping && snapshot.law.is_none()) || (before_initialization && snapshot.law.is_some())
        {
            return refuse(format!(
                "state {:?} does not fit its law state",
                snapshot.machine
            ));
        }
        if let Some((state, report)) = &snapshot.law {
            let lengths_ok = [
                &state.z,
                &state.e_ddot_0,
                &state.v,
                &report.e,
                &report.s,
                &report.vdot,
                &report.v_start,
            ]
            .iter()
            .all(|v| v.len() == n);
            if !lengths_ok {
                return refuse("its law state has the wrong lengths".into());
            }
            if let Err(e) = snapshot.parameters.check() {
                return refuse(format!("its parameters break a rule: {e}"));
            }
            let e = &snapshot.parameters.estimation;
            for (estimator, source) in [
                (&snapshot.acceleration_estimator, e.acceleration),
                (&snapshot.reference_estimator, e.reference),
            ] {
                if estimator.is_some() != (source == Source::Estimated)
                    || estimator.as_ref().is_some_and(|d| d.channels() != n)
                {
                    return refuse("its differentiators do not fit its parameters".into());
                }
            }
        }
        Ok(())
    }

    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<(), FmiError> {
        self.validate(snapshot)?;
        let controller = match &snapshot.law {
            None => None,
            Some((state, report)) => {
                let refuse =
                    |e: ftc_law::ParameterError| FmiError::error(format!("FMU state refused: {e}"));
                let mut controller =
                    Controller::new(&snapshot.parameters, &snapshot.v_start).map_err(refuse)?;
                controller.restore(state.clone(), report.clone());
                controller
                    .set_torque_limits(&snapshot.torque_limits)
                    .map_err(refuse)?;
                Some(controller)
            }
        };
        self.machine = snapshot.machine;
        self.time = snapshot.time;
        self.parameters = snapshot.parameters.clone();
        self.v_start.clone_from(&snapshot.v_start);
        self.torque_limits.clone_from(&snapshot.torque_limits);
        self.inputs.clone_from(&snapshot.inputs);
        self.controller = controller;
        self.acceleration_estimator
            .clone_from(&snapshot.acceleration_estimator);
        self.reference_estimator
            .clone_from(&snapshot.reference_estimator);
        self.used.clone_from(&snapshot.used);
        Ok(())
    }
}

/// The value of an `fmi2GetXXXStatus` call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StatusValue {
    Status(Status),
    Real(f64),
    Boolean(bool),
}
