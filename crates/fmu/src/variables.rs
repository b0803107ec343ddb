//! The one table of the FMU's variables. The model description, the getters and
//! setters, the FMU documentation and the README table are all made from it.

use crate::parameters::Field;
use ftc_law::Parameter;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalarType {
    Real,
    Integer,
}

impl ScalarType {
    /// The type's name in an FMI 2.0 description and messages.
    pub fn fmi2_name(self) -> &'static str {
        match self {
            ScalarType::Real => "Real",
            ScalarType::Integer => "Integer",
        }
    }

    /// The type's name in an FMI 3.0 description and messages.
    pub fn fmi3_name(self) -> &'static str {
        match self {
            ScalarType::Real => "Float64",
            ScalarType::Integer => "Int32",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Discrete,
    Continuous,
}

impl Causality {
    /// The name the model description gives it.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

impl Variability {
    /// The name the model description gives it.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

impl Initial {
    /// The name the model description gives it.
    pub fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Calculated => "calculated",
        }
    }
}

/// The inputs, in the order they are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    Position,
    Velocity,
    Acceleration,
    DesiredPosition,
    DesiredVelocity,
    DesiredAcceleration,
    DesiredJerk,
    FHat,
    MHat,
}

impl InputKind {
    /// The variable name (without the index).
    pub const fn name(self) -> &'static str {
        match self {
            InputKind::Position => "q",
            InputKind::Velocity => "qdot",
            InputKind::Acceleration => "qddot",
            InputKind::DesiredPosition => "q_d",
            InputKind::DesiredVelocity => "q_d_dot",
            InputKind::DesiredAcceleration => "q_d_ddot",
            InputKind::DesiredJerk => "q_d_dddot",
            InputKind::FHat => "F_hat",
            InputKind::MHat => "M_hat",
        }
    }

    /// The measured and desired motion, in store order: what a master sets every step.
    pub const MOTION: [InputKind; 7] = [
        InputKind::Position,
        InputKind::Velocity,
        InputKind::Acceleration,
        InputKind::DesiredPosition,
        InputKind::DesiredVelocity,
        InputKind::DesiredAcceleration,
        InputKind::DesiredJerk,
    ];

    /// Where this input starts in the flat input store of an `n`-joint instance.
    pub fn offset(self, n: usize) -> usize {
        (self as usize) * n
    }

    pub fn len(self, n: usize) -> usize {
        if self == InputKind::MHat {
            n * n
        } else {
            n
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    Torque,
    Error,
    SlidingVariable,
    ErrorNorm,
    Kappa,
    /// How many joints ended the last step at their torque limit.
    Saturated,
    /// What the law used at the start of the last step (input or estimate).
    AccelerationUsed,
    DesiredVelocityUsed,
    DesiredAccelerationUsed,
    DesiredJerkUsed,
    /// How the last step took `q''`: the code of [`ftc_law::AccelerationTaken`].
    AccelerationInForce,
    /// The torque output the last step handed out: a `torque_output` code.
    TorqueOutputInForce,
}

impl OutputKind {
    /// For the `*_used` outputs, their block in the instance's store of used values.
    pub fn used_block(self) -> Option<usize> {
        match self {
            OutputKind::AccelerationUsed => Some(0),
            OutputKind::DesiredVelocityUsed => Some(1),
            OutputKind::DesiredAccelerationUsed => Some(2),
            OutputKind::DesiredJerkUsed => Some(3),
            _ => None,
        }
    }
}

/// Where a variable's value lives in an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    Parameter(Field),
    TorqueStart(usize),
    TorqueLimit(usize),
    /// Index into the flat input store.
    Input(usize),
    Output(OutputKind, usize),
    Mu,
    Rho,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub scalar_type: ScalarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub description: String,
    pub location: Location,
}

/// What a row of the table stands for; [`Row::location`] places one element of it.
#[derive(Debug, Clone, Copy)]
enum Quantity {
    Parameter(Field),
    TorqueStart,
    TorqueLimit,
    Input(InputKind),
    Output(OutputKind),
    Mu,
    Rho,
}

/// One row of the table: a scalar, or a vector or matrix over the joints.
struct Row {
    name: &'static str,
    shape: Shape,
    scalar_type: ScalarType,
    causality: Causality,
    unit: Option<&'static str>,
    description: &'static str,
    quantity: Quantity,
}

impl Row {
    /// The location of element `flat` (row-major for a matrix) for `n` joints.
    fn location(&self, n: usize, flat: usize) -> Location {
        match self.quantity {
            Quantity::Parameter(field) => Location::Parameter(field),
            Quantity::TorqueStart => Location::TorqueStart(flat),
            Quantity::TorqueLimit => Location::TorqueLimit(flat),
            Quantity::Input(kind) => Location::Input(kind.offset(n) + flat),
            Quantity::Output(kind) => Location::Output(kind, flat),
            Quantity::Mu => Location::Mu,
            Quantity::Rho => Location::Rho,
        }
    }
}

const fn parameter(field: Field, unit: Option<&'static str>, description: &'static str) -> Row {
    Row {
        name: field.name(),
        shape: Shape::Scalar,
        scalar_type: if field.is_integer() {
            ScalarType::Integer
        } else {
            ScalarType::Real
        },
        causality: Causality::Parameter,
        unit,
        description,
        quantity: Quantity::Parameter(field),
    }
}

const fn input(kind: InputKind, unit: &'static str, description: &'static str) -> Row {
    Row {
        name: kind.name(),
        shape: if matches!(kind, InputKind::MHat) {
            Shape::Matrix
        } else {
            Shape::Vector
        },
        scalar_type: ScalarType::Real,
        causality: Causality::Input,
        unit: Some(unit),
        description,
        quantity: Quantity::Input(kind),
    }
}

const fn output(kind: OutputKind, unit: Option<&'static str>, description: &'static str) -> Row {
    Row {
        name: match kind {
            OutputKind::Torque => "v",
            OutputKind::Error => "e",
            OutputKind::SlidingVariable => "s",
            OutputKind::ErrorNorm => "e_norm",
            OutputKind::Kappa => "kappa",
            OutputKind::Saturated => "saturated",
            OutputKind::AccelerationUsed => "qddot_used",
            OutputKind::DesiredVelocityUsed => "q_d_dot_used",
            OutputKind::DesiredAccelerationUsed => "q_d_ddot_used",
            OutputKind::DesiredJerkUsed => "q_d_dddot_used",
            OutputKind::AccelerationInForce => "acceleration_in_force",
            OutputKind::TorqueOutputInForce => "torque_output_in_force",
        },
        shape: if matches!(
            kind,
            OutputKind::ErrorNorm
                | OutputKind::Kappa
                | OutputKind::Saturated
                | OutputKind::AccelerationInForce
                | OutputKind::TorqueOutputInForce
        ) {
            Shape::Scalar
        } else {
            Shape::Vector
        },
        // Every output is Real: some masters read all outputs with fmi2GetReal.
        scalar_type: ScalarType::Real,
        causality: Causality::Output,
        unit,
        description,
        quantity: Quantity::Output(kind),
    }
}

const ROWS: &[Row] = &[
    parameter(
        Field::Law(Parameter::A),
        None,
        "numerator of the exponent a/b; odd, a < b < 2a",
    ),
    parameter(Field::Law(Parameter::B), None, "denominator of the exponent a/b; odd"),
    parameter(Field::Law(Parameter::K1), None, "gain on e^[alpha1]; k2 k3 > k1"),
    parameter(Field::Law(Parameter::K2), None, "gain on e'^[alpha2]"),
    parameter(Field::Law(Parameter::K3), None, "gain on e''^[alpha3]"),
    parameter(
        Field::Law(Parameter::LambdaMinInvM),
        Some("1/(kg.m2)"),
        "lower bound of the eigenvalues of M(q)^-1 over the workspace",
    ),
    parameter(
        Field::Law(Parameter::LambdaMaxInvM),
        Some("1/(kg.m2)"),
        "upper bound of the eigenvalues of M(q)^-1 over the workspace",
    ),
    parameter(Field::Law(Parameter::C3), None, "bound (5): coefficient of ||q'|| ||q''||"),
    parameter(Field::Law(Parameter::C4), None, "bound (5): coefficient of ||q'||^3"),
    parameter(Field::Law(Parameter::C5), None, "bound (5): coefficient of ||q'||"),
    parameter(
        Field::Law(Parameter::Alpha1_0),
        Some("N.m/s"),
        "bound on ||dD/dt||: alpha1(t) = alpha1_0 + alpha1_1 t",
    ),
    parameter(Field::Law(Parameter::Alpha1_1), Some("N.m/s2"), "growth rate of alpha1(t)"),
    parameter(
        Field::Law(Parameter::Eta),
        Some("rad/s3"),
        "reaching margin of the sliding variable",
    ),
    parameter(
        Field::InertiaEstimate,
        None,
        "0: Mh = mu I from the eigenvalue bounds; 1: Mh = the M_hat input, with the F_hat input; 2: M_hat and F_hat from the nominal model packaged in the FMU (resources/nominal_model.json and its URDF), evaluated at each step",
    ),
    parameter(
        Field::Law(Parameter::RhoModel),
        None,
        "declared bound on ||M^-1 M_hat - I|| (< 1), used when inertia_estimate = 1 or 2",
    ),
    parameter(
        Field::Discretization,
        None,
        "0: implicit unit vector (no chattering); 1: explicit sign (for comparison); 2: implicit, applied to s predicted over the step with the equivalent disturbance the last step revealed; 3 (the start value): inferred, 2 with a nominal model (inertia_estimate = 1 or 2) while qddot carries the arm's acceleration, 0 otherwise",
    ),
    parameter(
        Field::Law(Parameter::ReachingSteps),
        None,
        "implicit step: u1 = -min(kappa, ||s|| / (reaching_steps h)) s/||s||; 1 for a measured qddot or the step means, about 10 with the differentiator",
    ),
    parameter(
        Field::AccelerationSource,
        None,
        "0: q'' from the qddot input; 1: estimated from qdot by an order-1 robust exact differentiator; 2: estimated from qdot's change over each step and the law's own torque changes (no timing: acceleration_timing then does not apply); 3 (the start value): inferred, the qddot input while it carries the arm's acceleration, 2 while it stays unchanged as qdot moves (not connected, or disconnected)",
    ),
    parameter(
        Field::ReferenceDerivatives,
        None,
        "0: the q_d_dot, q_d_ddot, q_d_dddot inputs; 1: estimated from q_d (order-4 robust exact differentiator)",
    ),
    parameter(
        Field::AccelerationTiming,
        None,
        "0: the qddot input is the acceleration under the torque acting from this instant on; 1: under the torque of the step that just ended (an arm FMU's output in a Jacobi master), to which the law adds Mh^-1 (v_k - v_(k-1)); 2 (the start value): inferred from how qdot's change over each step departs from the qddot handed, in step with the torque's changes",
    ),
    parameter(
        Field::JumpEstimate,
        None,
        "with acceleration_timing = 1 and inertia_estimate = 0: 0: the torque's change over mu; 1: the arm's response M^-1 identified from its own jumps while the loop runs (only under a master that does hand the acceleration of the step just ended; the start value; with acceleration_source = 3 and qddot not connected, identified from qdot and used to correct the estimate where the arm holds the torque handed out)",
    ),
    parameter(
        Field::TorqueOutput,
        None,
        "0: the output v is the torque reached at the step's end, v(t + h), to ramp with its derivative (first-order hold); 1: v(t + h) + h v'/2, the mean over the next step of the torque continued at its rate, for a master that holds each output over the step from the point it is handed out at (zero-order hold: a Jacobi master, dependency order); 2: v(t + h) - h v'/2, the mean of the torque over the step just taken, for a master that has the arm hold each output over the step that computed it (Gauss-Seidel, this FMU stepped first); 1 and 2 hand out a derivative of 0, so that a first-order hold holds them; 3 (the start value): inferred from the signals with a nominal model (inertia_estimate = 1 or 2) while qddot carries the arm's acceleration, 1 or 2 for the master's hold, 0 where it ramps the torque but 1 in Jacobi order; 0 otherwise",
    ),
    parameter(
        Field::Law(Parameter::LipschitzAcceleration),
        Some("rad/s3"),
        "bound on the jerk |q'''|, for the differentiator of qdot",
    ),
    parameter(
        Field::Law(Parameter::LipschitzReference),
        Some("rad/s5"),
        "bound on |d^5 q_d/dt^5|, for the differentiator of q_d",
    ),
    Row {
        name: "mu",
        shape: Shape::Scalar,
        scalar_type: ScalarType::Real,
        causality: Causality::CalculatedParameter,
        unit: Some("kg.m2"),
        description: "scalar inertia estimate 2 / (lambda_min_invM + lambda_max_invM)",
        quantity: Quantity::Mu,
    },
    Row {
        name: "rho",
        shape: Shape::Scalar,
        scalar_type: ScalarType::Real,
        causality: Causality::CalculatedParameter,
        unit: None,
        description: "bound in force on ||M^-1 Mh - I||: from the eigenvalue bounds, or rho_model",
        quantity: Quantity::Rho,
    },
    Row {
        name: "torque_limit",
        shape: Shape::Vector,
        scalar_type: ScalarType::Real,
        causality: Causality::Parameter,
        unit: Some("N.m"),
        description: "actuator limit |v[i]| <= torque_limit[i]; 0 for none",
        quantity: Quantity::TorqueLimit,
    },
    Row {
        name: "v_start",
        shape: Shape::Vector,
        scalar_type: ScalarType::Real,
        causality: Causality::Parameter,
        unit: Some("N.m"),
        description: "torque at the start time",
        quantity: Quantity::TorqueStart,
    },
    input(InputKind::Position, "rad", "measured joint position"),
    input(InputKind::Velocity, "rad/s", "measured joint velocity"),
    input(InputKind::Acceleration, "rad/s2", "measured joint acceleration"),
    input(InputKind::DesiredPosition, "rad", "desired joint position"),
    input(
        InputKind::DesiredVelocity,
        "rad/s",
        "first derivative of the desired position",
    ),
    input(
        InputKind::DesiredAcceleration,
        "rad/s2",
        "second derivative of the desired position",
    ),
    input(
        InputKind::DesiredJerk,
        "rad/s3",
        "third derivative of the desired position",
    ),
    input(
        InputKind::FHat,
        "N.m/s",
        "known estimate of F in M q''' + F = v' (0 when no model is known; not read when inertia_estimate = 2)",
    ),
    input(
        InputKind::MHat,
        "kg.m2",
        "nominal inertia matrix M_hat(q), read when inertia_estimate = 1",
    ),
    output(
        OutputKind::Torque,
        Some("N.m"),
        "joint torque command (no direct feedthrough; dv/dt as its first output derivative)",
    ),
    output(
        OutputKind::Error,
        Some("rad"),
        "tracking error q - q_d at the start of the last step",
    ),
    output(
        OutputKind::SlidingVariable,
        Some("rad/s2"),
        "integral sliding variable at the start of the last step",
    ),
    output(
        OutputKind::ErrorNorm,
        Some("rad"),
        "||e|| at the start of the last step",
    ),
    output(
        OutputKind::Kappa,
        Some("rad/s3"),
        "robust gain of the last step",
    ),
    output(
        OutputKind::Saturated,
        None,
        "number of joints whose torque ended the last step at torque_limit (0: no saturation)",
    ),
    output(
        OutputKind::AccelerationUsed,
        Some("rad/s2"),
        "q'' the law used at the start of the last step: the qddot input, or its estimate",
    ),
    output(
        OutputKind::DesiredVelocityUsed,
        Some("rad/s"),
        "q_d' the law used: the input, or its estimate",
    ),
    output(
        OutputKind::DesiredAccelerationUsed,
        Some("rad/s2"),
        "q_d'' the law used: the input, or its estimate",
    ),
    output(
        OutputKind::DesiredJerkUsed,
        Some("rad/s3"),
        "q_d''' the law used: the input, or its estimate",
    ),
    output(
        OutputKind::AccelerationInForce,
        None,
        "how the last step took q'': 0 estimated from q' (qddot not connected, or told so), 1 the qddot input, taken under the torque of the step that ended (Jacobi order) and corrected, 2 the qddot input, taken under the torque acting now and used as it is, 3 estimated from q' and corrected to the torque acting now with the arm's response identified from q' (the arm holds the torque handed out over each step), 4 estimated from q', what the torque each step computes moves the step means by taken out with the arm's response identified from q' (the arm holds over each step the torque computed in it, or a first-order hold ramps it)",
    ),
    output(
        OutputKind::TorqueOutputInForce,
        None,
        "the torque the last step handed out, as a torque_output code: 0 the torque reached, 1 the mean to hold over the next step, 2 the mean over the step just taken (with torque_output = 3, what was inferred)",
    ),
];

/// The largest number of joints one FMU is packaged for.
pub const MAX_DOF: usize = 64;

/// `Ok` for a number of joints an FMU can be packaged for.
pub fn check_dof(n: usize) -> Result<(), String> {
    if n == 0 || n > MAX_DOF {
        return Err(format!(
            "--dof {n}: the number of joints must be 1 to {MAX_DOF}"
        ));
    }
    Ok(())
}

impl Row {
    fn variability_and_initial(&self) -> (Variability, Option<Initial>) {
        match self.causality {
            Causality::Parameter => (Variability::Fixed, Some(Initial::Exact)),
            Causality::CalculatedParameter => (Variability::Fixed, Some(Initial::Calculated)),
            Causality::Input => (Variability::Continuous, None),
            // A count or a code, changed only at communication points.
            Causality::Output
                if matches!(
                    self.quantity,
                    Quantity::Output(
                        OutputKind::Saturated
                            | OutputKind::AccelerationInForce
                            | OutputKind::TorqueOutputInForce
                    )
                ) =>
            {
                (Variability::Discrete, Some(Initial::Calculated))
            }
            Causality::Output => (Variability::Continuous, Some(Initial::Calculated)),
        }
    }
}

/// The shape of a variable of the FMI 3.0 FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Scalar,
    /// `n` elements.
    Vector,
    /// `n x n`, row-major.
    Matrix,
}

impl Shape {
    pub fn len(self, n: usize) -> usize {
        match self {
            Shape::Scalar => 1,
            Shape::Vector => n,
            Shape::Matrix => n * n,
        }
    }
}

/// A row of the table as the FMI 3.0 FMU declares it: one variable, an
/// array over the joints where the FMI 2.0 FMU has one variable per element.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayVariable {
    pub name: &'static str,
    pub shape: Shape,
    pub scalar_type: ScalarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub description: &'static str,
    /// Its row in the table.
    row: usize,
}

impl ArrayVariable {
    /// The location of element `flat` (row-major for a matrix) for `n` joints.
    pub fn location(&self, n: usize, flat: usize) -> Location {
        ROWS[self.row].location(n, flat)
    }
}

/// The table's rows in order, each one FMI 3.0 variable.
pub fn array_variables() -> Vec<ArrayVariable> {
    ROWS.iter()
        .enumerate()
        .map(|(index, row)| {
            let (variability, initial) = row.variability_and_initial();
            ArrayVariable {
                name: row.name,
                shape: row.shape,
                scalar_type: row.scalar_type,
                causality: row.causality,
                variability,
                initial,
                unit: row.unit,
                description: row.description,
                row: index,
            }
        })
        .collect()
}

/// All variables of the FMU for `n` joints, value reference = position in the list.
pub fn variables(n: usize) -> Vec<Variable> {
    let mut list = Vec::new();
    for row in ROWS {
        let (variability, initial) = row.variability_and_initial();
        let mut push = |name: String, flat: usize| {
            list.push(Variable {
                name,
                value_reference: list.len() as u32,
                scalar_type: row.scalar_type,
                causality: row.causality,
                variability,
                initial,
                unit: row.unit,
                description: row.description.to_string(),
                location: row.location(n, flat),
            })
        };
        match row.shape {
            Shape::Scalar => push(row.name.to_string(), 0),
            Shape::Vector => {
                for i in 0..n {
                    push(format!("{}[{}]", row.name, i + 1), i);
                }
            }
            Shape::Matrix => {
                for i in 0..n {
                    for j in 0..n {
                        push(format!("{}[{},{}]", row.name, i + 1, j + 1), i * n + j);
                    }
                }
            }
        }
    }
    list
}

/// The units the table uses, with their SI base-unit exponents
/// `(kg, m, s, rad)`, for the description's UnitDefinitions.
pub const UNITS: &[(&str, [i32; 4])] = &[
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("rad/s3", [0, 0, -3, 1]),
    ("rad/s5", [0, 0, -5, 1]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m/s", [1, 2, -3, 0]),
    ("N.m/s2", [1, 2, -4, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("1/(kg.m2)", [-1, -2, 0, 0]),
];
