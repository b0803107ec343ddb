//! The law's parameters as FMU variables: the numeric ones under the law's own
//! names, Real or Integer (the odd exponent pair), and the choices as Integer
//! codes.

use ftc_law::{
    AccelerationSource, AccelerationTiming, Discretization, InertiaEstimate, JumpEstimate,
    NominalSource, Parameter, ParameterError, Parameters, Source, TorqueOutput,
};
use std::fmt;

/// The parameters an instance starts with (the description's start values):
/// the law's defaults, with the acceleration's source and timing, the
/// discretization and the torque output inferred (a master's order, and
/// whether its arm reports `q''`, are not for the user to declare), the jump
/// of `q''` a torque change makes identified from the arm's response where
/// the law corrects for it, and with a nominal model packaged in the FMU
/// `inertia_estimate = 2`.
pub fn start_parameters(packaged_model: bool) -> Parameters {
    let mut parameters = Parameters {
        acceleration_timing: AccelerationTiming::Inferred,
        jump_estimate: JumpEstimate::Identified,
        discretization: Discretization::Inferred,
        torque_output: TorqueOutput::Inferred,
        ..Parameters::default()
    };
    parameters.estimation.acceleration = AccelerationSource::Inferred;
    if packaged_model {
        parameters.inertia_estimate = InertiaEstimate::Model;
        parameters.estimation.nominal = NominalSource::Packaged;
    }
    parameters
}

/// One parameter variable of the FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    Law(Parameter),
    InertiaEstimate,
    Discretization,
    AccelerationSource,
    ReferenceDerivatives,
    AccelerationTiming,
    JumpEstimate,
    TorqueOutput,
}

/// The coded choices, in the order the variable table lists them.
const CHOICES: [Field; 7] = [
    Field::InertiaEstimate,
    Field::Discretization,
    Field::AccelerationSource,
    Field::ReferenceDerivatives,
    Field::AccelerationTiming,
    Field::JumpEstimate,
    Field::TorqueOutput,
];

impl Field {
    /// Every parameter variable: the law's numbers, then the choices.
    pub fn all() -> impl Iterator<Item = Field> {
        Parameter::ALL.into_iter().map(Field::Law).chain(CHOICES)
    }

    pub const fn name(self) -> &'static str {
        match self {
            Field::Law(parameter) => parameter.name(),
            Field::InertiaEstimate => "inertia_estimate",
            Field::Discretization => "discretization",
            Field::AccelerationSource => "acceleration_source",
            Field::ReferenceDerivatives => "reference_derivatives",
            Field::AccelerationTiming => "acceleration_timing",
            Field::JumpEstimate => "jump_estimate",
            Field::TorqueOutput => "torque_output",
        }
    }

    /// Integer-valued parameters (FMI Integer); the others are Real.
    pub const fn is_integer(self) -> bool {
        match self {
            Field::Law(parameter) => parameter.is_integral(),
            _ => true,
        }
    }

    /// What each code of a choice means, for its refusal message.
    fn codes(self) -> &'static str {
        match self {
            Field::InertiaEstimate => {
                "must be 0 (scalar mu I from the eigenvalue bounds), 1 (the M_hat and F_hat inputs) or 2 (the nominal model packaged in the FMU)"
            }
            Field::Discretization => {
                "must be 0 (implicit), 1 (explicit), 2 (implicit, predicting s with the last step's disturbance) or 3 (inferred: 2 with a nominal model and qddot connected, 0 otherwise)"
            }
            Field::AccelerationSource => {
                "must be 0 (the qddot input), 1 (estimated from qdot by a differentiator), 2 (estimated from qdot's change over each step) or 3 (inferred: the qddot input while it carries the arm's acceleration, 2 while it does not)"
            }
            Field::ReferenceDerivatives => {
                "must be 0 (the q_d_dot, q_d_ddot, q_d_dddot inputs) or 1 (estimated from q_d)"
            }
            Field::AccelerationTiming => {
                "must be 0 (qddot under the torque acting from this instant on), 1 (under the torque of the step that just ended) or 2 (inferred from the signals)"
            }
            Field::JumpEstimate => {
                "must be 0 (Mh^-1 times the torque's change) or 1 (the arm's response identified while the loop runs)"
            }
            Field::TorqueOutput => {
                "must be 0 (the torque reached, v(t + h)), 1 (the mean to hold over the next step, v(t + h) + h v'/2), 2 (the mean over the step just taken, v(t + h) - h v'/2) or 3 (inferred from the master's hold with a nominal model and qddot connected; 0 otherwise)"
            }
            Field::Law(_) => "",
        }
    }
}

/// A value of a parameter, as the FMU exchanges it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
}

impl Value {
    fn number(self) -> f64 {
        match self {
            Value::Real(x) => x,
            Value::Integer(i) => f64::from(i),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
        }
    }
}

fn source_code(source: Source) -> i32 {
    match source {
        Source::Input => 0,
        Source::Estimated => 1,
    }
}

/// The `torque_output` code of `output`.
pub fn torque_output_code(output: TorqueOutput) -> i32 {
    match output {
        TorqueOutput::Reached => 0,
        TorqueOutput::HeldMean => 1,
        TorqueOutput::StepMean => 2,
        TorqueOutput::Inferred => 3,
    }
}

/// The value of `field` in `parameters`, typed as the FMU declares it.
pub fn get(parameters: &Parameters, field: Field) -> Value {
    let code = match field {
        Field::Law(parameter) if parameter.is_integral() => parameters.value(parameter) as i32,
        Field::Law(parameter) => return Value::Real(parameters.value(parameter)),
        Field::InertiaEstimate => {
            match (parameters.inertia_estimate, parameters.estimation.nominal) {
                (InertiaEstimate::Scalar, _) => 0,
                (InertiaEstimate::Model, NominalSource::Inputs) => 1,
                (InertiaEstimate::Model, NominalSource::Packaged) => 2,
            }
        }
        Field::Discretization => match parameters.discretization {
            Discretization::Implicit => 0,
            Discretization::Explicit => 1,
            Discretization::Predictive => 2,
            Discretization::Inferred => 3,
        },
        Field::AccelerationSource => match parameters.estimation.acceleration {
            AccelerationSource::Input => 0,
            AccelerationSource::Differentiator => 1,
            AccelerationSource::StepMeans => 2,
            AccelerationSource::Inferred => 3,
        },
        Field::ReferenceDerivatives => source_code(parameters.estimation.reference),
        Field::AccelerationTiming => match parameters.acceleration_timing {
            AccelerationTiming::Current => 0,
            AccelerationTiming::PreviousTorque => 1,
            AccelerationTiming::Inferred => 2,
        },
        Field::JumpEstimate => match parameters.jump_estimate {
            JumpEstimate::Inertia => 0,
            JumpEstimate::Identified => 1,
        },
        Field::TorqueOutput => torque_output_code(parameters.torque_output),
    };
    Value::Integer(code)
}

/// Sets `field` after checking the value's type and the rule of that
/// parameter alone (see [`Parameters::set`]).
pub fn set(parameters: &mut Parameters, field: Field, value: Value) -> Result<(), ParameterError> {
    let refuse = |rule| ParameterError {
        values: vec![(field.name(), value.number())],
        rule,
    };
    let code = match (field.is_integer(), value) {
        (true, Value::Real(_)) => return Err(refuse("is an Integer parameter")),
        (false, Value::Integer(_)) => return Err(refuse("is a Real parameter")),
        (_, Value::Integer(code)) => code,
        (_, Value::Real(_)) => 0,
    };
    if let Field::Law(parameter) = field {
        return parameters.set(parameter, value.number());
    }
    let largest = match field {
        Field::AccelerationSource | Field::Discretization | Field::TorqueOutput => 3,
        Field::InertiaEstimate | Field::AccelerationTiming => 2,
        _ => 1,
    };
    if !(0..=largest).contains(&code) {
        return Err(refuse(field.codes()));
    }
    let source = if code == 0 {
        Source::Input
    } else {
        Source::Estimated
    };
    match field {
        Field::InertiaEstimate => {
            parameters.inertia_estimate = if code == 0 {
                InertiaEstimate::Scalar
            } else {
                InertiaEstimate::Model
            };
            parameters.estimation.nominal = if code == 2 {
                NominalSource::Packaged
            } else {
                NominalSource::Inputs
            };
        }
        Field::Discretization => {
            parameters.discretization = match code {
                0 => Discretization::Implicit,
                1 => Discretization::Explicit,
                2 => Discretization::Predictive,
                _ => Discretization::Inferred,
            }
        }
        Field::AccelerationSource => {
            parameters.estimation.acceleration = match code {
                0 => AccelerationSource::Input,
                1 => AccelerationSource::Differentiator,
                2 => AccelerationSource::StepMeans,
                _ => AccelerationSource::Inferred,
            }
        }
        Field::ReferenceDerivatives => parameters.estimation.reference = source,
        Field::AccelerationTiming => {
            parameters.acceleration_timing = match code {
                0 => AccelerationTiming::Current,
                1 => AccelerationTiming::PreviousTorque,
                _ => AccelerationTiming::Inferred,
            }
        }
        Field::JumpEstimate => {
            parameters.jump_estimate = if code == 0 {
                JumpEstimate::Inertia
            } else {
                JumpEstimate::Identified
            }
        }
        Field::TorqueOutput => {
            parameters.torque_output = match code {
                0 => TorqueOutput::Reached,
                1 => TorqueOutput::HeldMean,
                2 => TorqueOutput::StepMean,
                _ => TorqueOutput::Inferred,
            }
        }
        Field::Law(_) => {}
    }
    Ok(())
}
