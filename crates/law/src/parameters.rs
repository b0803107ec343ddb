//! The law's parameters (docs/law.md sections 2-6) and the rules they obey.
//!
//! Names are the FMU variable names, so a refusal reads the same in the library
//! and in a master's log.

use serde::{Deserialize, Serialize};
use std::fmt;

/// How the inertia estimate `Mh` of the dynamic computed torque (6) is formed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum InertiaEstimate {
    /// `Mh = mu I` from the eigenvalue bounds of `M^-1` (seed, eq. 9).
    Scalar,
    /// `Mh = M_hat(q)`, a nominal inertia supplied every step, with the declared
    /// bound `||M^-1 M_hat - I|| <= rho_model < 1`.
    Model,
}

/// The sampled rule for the unit-vector term (docs/law.md section 6, step 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Discretization {
    /// `u1 = -min(kappa, ||s||/h) s/||s||`: no numerical chattering.
    Implicit,
    /// `u1 = -kappa s/||s||`: kept for comparison; it chatters.
    Explicit,
}

impl InertiaEstimate {
    pub fn code(self) -> i32 {
        match self {
            InertiaEstimate::Scalar => 0,
            InertiaEstimate::Model => 1,
        }
    }
}

impl Discretization {
    pub fn code(self) -> i32 {
        match self {
            Discretization::Implicit => 0,
            Discretization::Explicit => 1,
        }
    }
}

/// Every parameter of the law. Build one, change fields, then [`Parameters::check`]
/// (or construct a [`crate::Controller`], which checks).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub a: i32,
    pub b: i32,
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    pub lambda_min_inv_m: f64,
    pub lambda_max_inv_m: f64,
    pub c3: f64,
    pub c4: f64,
    pub c5: f64,
    pub alpha1_0: f64,
    pub alpha1_1: f64,
    pub eta: f64,
    pub inertia_estimate: InertiaEstimate,
    pub rho_model: f64,
    pub discretization: Discretization,
    /// The implicit step reaches `s = 0` over this many steps:
    /// `u1 = -min(kappa, ||s|| / (reaching_steps h)) s/||s||`. 1 is docs/law.md's
    /// rule; an estimated `q''` lags, and needs more (see the README).
    pub reaching_steps: f64,
    /// Where `q''` and the reference's derivatives come from (read by the FMU;
    /// the law itself takes whatever it is given).
    pub estimation: Estimation,
}

/// Whether a quantity is measured (an input) or estimated by a robust exact
/// differentiator ([`crate::estimation`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Source {
    Input,
    Estimated,
}

impl Source {
    pub fn code(self) -> i32 {
        match self {
            Source::Input => 0,
            Source::Estimated => 1,
        }
    }
}

/// The sources of `q''` and of `q_d', q_d'', q_d'''`, and the Lipschitz
/// constants of the differentiators that estimate them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimation {
    /// `q''` from the input, or from an order-1 differentiator of `q'`.
    pub acceleration: Source,
    /// The reference's derivatives from the inputs, or from an order-4 differentiator of `q_d`.
    pub reference: Source,
    /// Bound on the jerk `|q'''|`. Not on `q''''`: `v` is piecewise linear, so
    /// `q'''` jumps every step and only an order-1 differentiator of `q'` is exact.
    pub lipschitz_acceleration: f64,
    /// Bound on `|d^5 q_d/dt^5|`.
    pub lipschitz_reference: f64,
}

impl Default for Estimation {
    fn default() -> Self {
        Estimation {
            acceleration: Source::Input,
            reference: Source::Input,
            lipschitz_acceleration: 1000.0,
            lipschitz_reference: 10.0,
        }
    }
}

impl Default for Parameters {
    /// The 2-DOF vertical arm of docs/law.md section 7: gains from the bandwidth
    /// 5 1/s, eigenvalue bounds of its `M^-1`, and the bound (5) for its disturbance
    /// `0.5 (1 + t) (sin 2t, cos 3t)`.
    fn default() -> Self {
        let lam = 5.0;
        let sqrt13 = 13f64.sqrt();
        Parameters {
            a: 7,
            b: 9,
            k1: lam * lam * lam,
            k2: 3.0 * lam * lam,
            k3: 3.0 * lam,
            lambda_min_inv_m: 0.3,
            lambda_max_inv_m: 1.76,
            c3: 4.0,
            c4: 1.0,
            c5: 30.0,
            alpha1_0: 0.5 * (sqrt13 + 2f64.sqrt()),
            alpha1_1: 0.5 * sqrt13,
            eta: 1.0,
            inertia_estimate: InertiaEstimate::Scalar,
            rho_model: 0.5,
            discretization: Discretization::Implicit,
            reaching_steps: 1.0,
            estimation: Estimation::default(),
        }
    }
}

/// One parameter, by the name the FMU gives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    A,
    B,
    K1,
    K2,
    K3,
    LambdaMinInvM,
    LambdaMaxInvM,
    C3,
    C4,
    C5,
    Alpha1_0,
    Alpha1_1,
    Eta,
    InertiaEstimate,
    RhoModel,
    Discretization,
    ReachingSteps,
    AccelerationSource,
    ReferenceDerivatives,
    LipschitzAcceleration,
    LipschitzReference,
}

impl Field {
    pub const ALL: [Field; 21] = [
        Field::A,
        Field::B,
        Field::K1,
        Field::K2,
        Field::K3,
        Field::LambdaMinInvM,
        Field::LambdaMaxInvM,
        Field::C3,
        Field::C4,
        Field::C5,
        Field::Alpha1_0,
        Field::Alpha1_1,
        Field::Eta,
        Field::InertiaEstimate,
        Field::RhoModel,
        Field::Discretization,
        Field::ReachingSteps,
        Field::AccelerationSource,
        Field::ReferenceDerivatives,
        Field::LipschitzAcceleration,
        Field::LipschitzReference,
    ];

    pub const fn name(self) -> &'static str {
        match self {
            Field::A => "a",
            Field::B => "b",
            Field::K1 => "k1",
            Field::K2 => "k2",
            Field::K3 => "k3",
            Field::LambdaMinInvM => "lambda_min_invM",
            Field::LambdaMaxInvM => "lambda_max_invM",
            Field::C3 => "c3",
            Field::C4 => "c4",
            Field::C5 => "c5",
            Field::Alpha1_0 => "alpha1_0",
            Field::Alpha1_1 => "alpha1_1",
            Field::Eta => "eta",
            Field::InertiaEstimate => "inertia_estimate",
            Field::RhoModel => "rho_model",
            Field::Discretization => "discretization",
            Field::ReachingSteps => "reaching_steps",
            Field::AccelerationSource => "acceleration_source",
            Field::ReferenceDerivatives => "reference_derivatives",
            Field::LipschitzAcceleration => "lipschitz_acceleration",
            Field::LipschitzReference => "lipschitz_reference",
        }
    }

    /// Integer-valued parameters (FMI Integer); the others are Real.
    pub const fn is_integer(self) -> bool {
        matches!(
            self,
            Field::A
                | Field::B
                | Field::InertiaEstimate
                | Field::Discretization
                | Field::AccelerationSource
                | Field::ReferenceDerivatives
        )
    }
}

/// A value of a parameter, as the FMU exchanges it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
        }
    }
}

/// A refused parameter set: which parameter(s), which value(s), which rule.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterError {
    /// `name = value` for each parameter the rule involves.
    pub values: Vec<(&'static str, Value)>,
    pub rule: &'static str,
}

impl ParameterError {
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.values.iter().map(|(name, _)| *name)
    }
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (name, value)) in self.values.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{name} = {value}")?;
        }
        write!(f, ": {}", self.rule)
    }
}

impl std::error::Error for ParameterError {}

impl Parameters {
    pub fn get(&self, field: Field) -> Value {
        use Value::{Integer, Real};
        match field {
            Field::A => Integer(self.a),
            Field::B => Integer(self.b),
            Field::K1 => Real(self.k1),
            Field::K2 => Real(self.k2),
            Field::K3 => Real(self.k3),
            Field::LambdaMinInvM => Real(self.lambda_min_inv_m),
            Field::LambdaMaxInvM => Real(self.lambda_max_inv_m),
            Field::C3 => Real(self.c3),
            Field::C4 => Real(self.c4),
            Field::C5 => Real(self.c5),
            Field::Alpha1_0 => Real(self.alpha1_0),
            Field::Alpha1_1 => Real(self.alpha1_1),
            Field::Eta => Real(self.eta),
            Field::InertiaEstimate => Integer(self.inertia_estimate.code()),
            Field::RhoModel => Real(self.rho_model),
            Field::Discretization => Integer(self.discretization.code()),
            Field::ReachingSteps => Real(self.reaching_steps),
            Field::AccelerationSource => Integer(self.estimation.acceleration.code()),
            Field::ReferenceDerivatives => Integer(self.estimation.reference.code()),
            Field::LipschitzAcceleration => Real(self.estimation.lipschitz_acceleration),
            Field::LipschitzReference => Real(self.estimation.lipschitz_reference),
        }
    }

    /// Sets one parameter after checking the rules that concern it alone; rules
    /// that tie several parameters together are left to [`Parameters::check`],
    /// so that a master may set them one at a time in any order.
    pub fn set(&mut self, field: Field, value: Value) -> Result<(), ParameterError> {
        let refuse = |rule| ParameterError {
            values: vec![(field.name(), value)],
            rule,
        };
        match (field.is_integer(), value) {
            (true, Value::Real(_)) => return Err(refuse("is an Integer parameter")),
            (false, Value::Integer(_)) => return Err(refuse("is a Real parameter")),
            _ => {}
        }
        single_field_rule(field, value).map_err(refuse)?;
        match (field, value) {
            (Field::A, Value::Integer(i)) => self.a = i,
            (Field::B, Value::Integer(i)) => self.b = i,
            (Field::InertiaEstimate, Value::Integer(i)) => {
                self.inertia_estimate = if i == 0 {
                    InertiaEstimate::Scalar
                } else {
                    InertiaEstimate::Model
                }
            }
            (Field::Discretization, Value::Integer(i)) => {
                self.discretization = if i == 0 {
                    Discretization::Implicit
                } else {
                    Discretization::Explicit
                }
            }
            (Field::AccelerationSource, Value::Integer(i)) => {
                self.estimation.acceleration = source(i)
            }
            (Field::ReferenceDerivatives, Value::Integer(i)) => {
                self.estimation.reference = source(i)
            }
            (_, Value::Real(x)) => *self.real_mut(field) = x,
            (_, Value::Integer(_)) => unreachable!("integer fields are matched above"),
        }
        Ok(())
    }

    fn real_mut(&mut self, field: Field) -> &mut f64 {
        match field {
            Field::K1 => &mut self.k1,
            Field::K2 => &mut self.k2,
            Field::K3 => &mut self.k3,
            Field::LambdaMinInvM => &mut self.lambda_min_inv_m,
            Field::LambdaMaxInvM => &mut self.lambda_max_inv_m,
            Field::C3 => &mut self.c3,
            Field::C4 => &mut self.c4,
            Field::C5 => &mut self.c5,
            Field::Alpha1_0 => &mut self.alpha1_0,
            Field::Alpha1_1 => &mut self.alpha1_1,
            Field::Eta => &mut self.eta,
            Field::RhoModel => &mut self.rho_model,
            Field::ReachingSteps => &mut self.reaching_steps,
            Field::LipschitzAcceleration => &mut self.estimation.lipschitz_acceleration,
            Field::LipschitzReference => &mut self.estimation.lipschitz_reference,
            Field::A
            | Field::B
            | Field::InertiaEstimate
            | Field::Discretization
            | Field::AccelerationSource
            | Field::ReferenceDerivatives => {
                unreachable!("{} is an Integer parameter", field.name())
            }
        }
    }

    /// All rules: each parameter's own, then those that tie parameters together.
    pub fn check(&self) -> Result<(), ParameterError> {
        for field in Field::ALL {
            let value = self.get(field);
            single_field_rule(field, value).map_err(|rule| ParameterError {
                values: vec![(field.name(), value)],
                rule,
            })?;
        }
        let joint = |fields: &[Field], rule| ParameterError {
            values: fields.iter().map(|&f| (f.name(), self.get(f))).collect(),
            rule,
        };
        let (a, b) = (i64::from(self.a), i64::from(self.b));
        if !(a < b && b < 2 * a) {
            return Err(joint(&[Field::A, Field::B], "must satisfy a < b < 2a"));
        }
        if self.k2 * self.k3 <= self.k1 {
            return Err(joint(
                &[Field::K1, Field::K2, Field::K3],
                "must satisfy k2 * k3 > k1 (s^3 + k3 s^2 + k2 s + k1 Hurwitz)",
            ));
        }
        if self.lambda_min_inv_m > self.lambda_max_inv_m {
            return Err(joint(
                &[Field::LambdaMinInvM, Field::LambdaMaxInvM],
                "must satisfy lambda_min_invM <= lambda_max_invM",
            ));
        }
        Ok(())
    }

    /// `mu = 2 / (lmin + lmax)`, the scalar inertia estimate (seed, eq. 9).
    pub fn mu(&self) -> f64 {
        2.0 / (self.lambda_min_inv_m + self.lambda_max_inv_m)
    }

    /// The bound `rho` in force: from the eigenvalue bounds for the scalar
    /// estimate, the declared `rho_model` for the nominal model.
    pub fn rho(&self) -> f64 {
        match self.inertia_estimate {
            InertiaEstimate::Scalar => {
                (self.lambda_max_inv_m - self.lambda_min_inv_m)
                    / (self.lambda_max_inv_m + self.lambda_min_inv_m)
            }
            InertiaEstimate::Model => self.rho_model,
        }
    }
}

fn source(code: i32) -> Source {
    if code == 0 {
        Source::Input
    } else {
        Source::Estimated
    }
}

/// The rule one parameter obeys by itself, or `Ok` if `value` keeps it.
fn single_field_rule(field: Field, value: Value) -> Result<(), &'static str> {
    match value {
        Value::Integer(i) => match field {
            Field::A | Field::B if i <= 0 || i % 2 == 0 => Err("must be a positive odd integer"),
            Field::InertiaEstimate if !(0..=1).contains(&i) => {
                Err("must be 0 (scalar mu I from the eigenvalue bounds) or 1 (the M_hat input)")
            }
            Field::Discretization if !(0..=1).contains(&i) => {
                Err("must be 0 (implicit) or 1 (explicit)")
            }
            Field::AccelerationSource if !(0..=1).contains(&i) => {
                Err("must be 0 (the qddot input) or 1 (estimated from qdot)")
            }
            Field::ReferenceDerivatives if !(0..=1).contains(&i) => {
                Err("must be 0 (the q_d_dot, q_d_ddot, q_d_dddot inputs) or 1 (estimated from q_d)")
            }
            _ => Ok(()),
        },
        Value::Real(x) if !x.is_finite() => Err("must be a finite number"),
        Value::Real(x) => match field {
            Field::K1 | Field::K2 | Field::K3 | Field::Eta if x <= 0.0 => Err("must be > 0"),
            Field::LipschitzAcceleration | Field::LipschitzReference if x <= 0.0 => {
                Err("must be > 0")
            }
            Field::LambdaMinInvM if x <= 0.0 => Err("must be > 0 (M^-1 is positive definite)"),
            Field::LambdaMaxInvM if x <= 0.0 => Err("must be > 0 (M^-1 is positive definite)"),
            Field::C3 | Field::C4 | Field::C5 | Field::Alpha1_0 | Field::Alpha1_1 if x < 0.0 => {
                Err("must be >= 0")
            }
            Field::RhoModel if !(0.0..1.0).contains(&x) => Err("must satisfy 0 <= rho_model < 1"),
            Field::ReachingSteps if x < 1.0 => Err("must be >= 1"),
            _ => Ok(()),
        },
    }
}

/// The homogeneous exponents of docs/law.md section 3, from one odd pair (a, b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exponents {
    /// `a / (3b - 2a)`, on `e`.
    pub alpha1: f64,
    /// `a / (2b - a)`, on `e'`.
    pub alpha2: f64,
    /// `a / b`, on `e''`.
    pub alpha3: f64,
}

impl Exponents {
    pub fn from_pair(a: i32, b: i32) -> Self {
        let (a, b) = (f64::from(a), f64::from(b));
        Exponents {
            alpha1: a / (3.0 * b - 2.0 * a),
            alpha2: a / (2.0 * b - a),
            alpha3: a / b,
        }
    }
}
