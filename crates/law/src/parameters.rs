//! The law's parameters (docs/law.md sections 2-6) and the rules they obey.
//!
//! Each numeric parameter has the name of its symbol in docs/law.md (the FMU
//! gives its variables the same names, so a refusal reads the same in the
//! library and in a master's log); the choices are enums.

use serde::{Deserialize, Serialize};
use std::fmt;

/// How the inertia estimate `Mh` of the dynamic computed torque (6) is formed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum InertiaEstimate {
    /// `Mh = mu I` from the eigenvalue bounds of `M^-1` (docs/law.md, eq. 9).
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
    /// The implicit rule applied to `s` predicted over the step with the
    /// equivalent disturbance the last step revealed (docs/law.md section 10):
    /// removes the `h` times the unmodelled dynamics that the implicit rule
    /// leaves in `s`.
    Predictive,
    /// [`Self::Predictive`] with a nominal inertia ([`InertiaEstimate::Model`]),
    /// whose declared `rho_model` keeps the prediction stable, while the
    /// `qddot` input carries the arm's acceleration (inferred,
    /// [`crate::coupling`]); [`Self::Implicit`] otherwise.
    Inferred,
}

/// When the measured `q''` was taken, relative to the torque: a master that
/// steps the arm and the controller side by side (Jacobi) hands the controller
/// the arm's acceleration under the torque of the step that just ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AccelerationTiming {
    /// `q''` under the torque acting from this instant on.
    Current,
    /// `q''` under the torque of the step that just ended; the law adds
    /// `Mh^-1 (v_k - v_(k-1))`, the change its own last step made.
    PreviousTorque,
    /// One of the two, inferred from the signals while the loop runs
    /// ([`crate::coupling`]); until the evidence says, [`Self::Current`].
    Inferred,
}

/// How the law estimates the jump of `q''` that its torque's change makes,
/// for [`AccelerationTiming::PreviousTorque`] with the scalar `Mh`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JumpEstimate {
    /// `Mh^-1 (v_k - v_(k-1))`: `(v_k - v_(k-1)) / mu`.
    Inertia,
    /// `M^-1` identified from the arm's own jumps while the loop runs
    /// ([`crate::response::TorqueResponse`]). Only where the master hands the
    /// acceleration of the step that just ended: under the wrong timing the
    /// fit learns the wrong jumps and the loop can diverge.
    Identified,
}

/// What the torque output is: the torque the law reached, or what a master
/// that holds each output over the next step (zero-order hold) should hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TorqueOutput {
    /// `v(t + h)`; with its rate `v'` a master can ramp it (first-order hold).
    Reached,
    /// `v(t + h) + h v' / 2`: the mean over the next step of the torque ramp
    /// continued at its last rate, so that holding it applies over each step
    /// the mean torque the ramp would (docs/law.md section 10).
    HeldMean,
    /// `v(t + h) - h v' / 2`: the mean of the ramp over the step just taken,
    /// for a master that has the arm hold each output over the step that
    /// computed it (Gauss-Seidel, this controller stepped first).
    StepMean,
    /// With a nominal inertia ([`InertiaEstimate::Model`]) and the `qddot`
    /// input carrying the arm's acceleration, the mean the master's hold
    /// calls for, as inferred from the signals ([`crate::coupling`]):
    /// [`Self::HeldMean`] where the arm holds each output over the step from
    /// the point it is handed out at, [`Self::StepMean`] where over the step
    /// that computed it, [`Self::Reached`] where the master ramps it (but
    /// [`Self::HeldMean`] in Jacobi order); [`Self::Reached`] otherwise.
    Inferred,
}

impl TorqueOutput {
    /// Whether the output comes with its rate `v'` for a master to ramp it:
    /// a mean is to be held over its step, so its rate is 0.
    pub fn hands_out_a_rate(self) -> bool {
        matches!(self, TorqueOutput::Reached | TorqueOutput::Inferred)
    }

    /// What the output handed out is, for a log.
    pub fn describe(self) -> &'static str {
        match self {
            TorqueOutput::Reached | TorqueOutput::Inferred => "the torque output is the torque reached",
            TorqueOutput::HeldMean => {
                "the torque output is the mean to hold over the next step (the arm holds each output from the point it is handed out at)"
            }
            TorqueOutput::StepMean => {
                "the torque output is the mean over the step just taken (the arm holds each output over the step that computed it)"
            }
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
    /// rule; the differentiator's estimate of `q''` lags, and needs more.
    pub reaching_steps: f64,
    /// Where `q''` and the reference's derivatives come from (read by the FMU;
    /// the law itself takes whatever it is given).
    pub estimation: Estimation,
    pub acceleration_timing: AccelerationTiming,
    pub jump_estimate: JumpEstimate,
    pub torque_output: TorqueOutput,
}

/// Whether a quantity is measured (an input) or estimated by a robust exact
/// differentiator ([`crate::estimation`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Source {
    Input,
    Estimated,
}

/// Where `q''` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AccelerationSource {
    /// The `qddot` input.
    Input,
    /// An order-1 robust exact differentiator of `q'`
    /// ([`crate::estimation::Differentiator`]).
    Differentiator,
    /// The mean of `q''` over each step from the change of `q'`, carried to
    /// the step's end with the torque changes the law made
    /// ([`crate::estimation::StepMeans`]).
    StepMeans,
    /// The `qddot` input while it carries the arm's acceleration, the step
    /// means while it does not (not connected, or disconnected): inferred
    /// from the signals while the loop runs ([`crate::coupling`]).
    Inferred,
}

impl AccelerationSource {
    /// The estimator of `q''` from `q'` this source runs, if any.
    pub fn estimator(self) -> Option<AccelerationSource> {
        match self {
            AccelerationSource::Input => None,
            AccelerationSource::Inferred => Some(AccelerationSource::StepMeans),
            estimated => Some(estimated),
        }
    }
}

/// Where `M_hat` and `F_hat` come from with [`InertiaEstimate::Model`]
/// (read by the FMU; the law takes the matrix it is given).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NominalSource {
    /// The `M_hat` and `F_hat` inputs.
    Inputs,
    /// The nominal model packaged in the FMU, evaluated at each step's
    /// `q, q', q''`.
    Packaged,
}

/// The sources of `q''`, of `q_d', q_d'', q_d'''` and of the nominal model,
/// and the Lipschitz constants of the differentiators that estimate them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimation {
    pub acceleration: AccelerationSource,
    pub nominal: NominalSource,
    /// The reference's derivatives from the inputs, or from an order-4 differentiator of `q_d`.
    pub reference: Source,
    /// Bound on the jerk `|q'''|`, for the differentiator. Not on `q''''`: `v` is piecewise linear, so
    /// `q'''` jumps every step and only an order-1 differentiator of `q'` is exact.
    pub lipschitz_acceleration: f64,
    /// Bound on `|d^5 q_d/dt^5|`.
    pub lipschitz_reference: f64,
}

impl Default for Estimation {
    fn default() -> Self {
        Estimation {
            acceleration: AccelerationSource::Input,
            nominal: NominalSource::Inputs,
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
            acceleration_timing: AccelerationTiming::Current,
            jump_estimate: JumpEstimate::Inertia,
            torque_output: TorqueOutput::Reached,
        }
    }
}

/// One numeric parameter of the law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Parameter {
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
    RhoModel,
    ReachingSteps,
    LipschitzAcceleration,
    LipschitzReference,
}

impl Parameter {
    pub const ALL: [Parameter; 17] = [
        Parameter::A,
        Parameter::B,
        Parameter::K1,
        Parameter::K2,
        Parameter::K3,
        Parameter::LambdaMinInvM,
        Parameter::LambdaMaxInvM,
        Parameter::C3,
        Parameter::C4,
        Parameter::C5,
        Parameter::Alpha1_0,
        Parameter::Alpha1_1,
        Parameter::Eta,
        Parameter::RhoModel,
        Parameter::ReachingSteps,
        Parameter::LipschitzAcceleration,
        Parameter::LipschitzReference,
    ];

    pub const fn name(self) -> &'static str {
        match self {
            Parameter::A => "a",
            Parameter::B => "b",
            Parameter::K1 => "k1",
            Parameter::K2 => "k2",
            Parameter::K3 => "k3",
            Parameter::LambdaMinInvM => "lambda_min_invM",
            Parameter::LambdaMaxInvM => "lambda_max_invM",
            Parameter::C3 => "c3",
            Parameter::C4 => "c4",
            Parameter::C5 => "c5",
            Parameter::Alpha1_0 => "alpha1_0",
            Parameter::Alpha1_1 => "alpha1_1",
            Parameter::Eta => "eta",
            Parameter::RhoModel => "rho_model",
            Parameter::ReachingSteps => "reaching_steps",
            Parameter::LipschitzAcceleration => "lipschitz_acceleration",
            Parameter::LipschitzReference => "lipschitz_reference",
        }
    }

    /// The odd pair `(a, b)` is integral; every other parameter is a real number.
    pub const fn is_integral(self) -> bool {
        matches!(self, Parameter::A | Parameter::B)
    }

    /// The rule this parameter obeys by itself, or `Ok` if `value` keeps it.
    pub fn rule(self, value: f64) -> Result<(), &'static str> {
        use Parameter::*;
        if !value.is_finite() {
            return Err("must be a finite number");
        }
        match self {
            A | B if value <= 0.0 || value.fract() != 0.0 || value % 2.0 == 0.0 => {
                Err("must be a positive odd integer")
            }
            K1 | K2 | K3 | Eta | LipschitzAcceleration | LipschitzReference if value <= 0.0 => {
                Err("must be > 0")
            }
            LambdaMinInvM | LambdaMaxInvM if value <= 0.0 => {
                Err("must be > 0 (M^-1 is positive definite)")
            }
            C3 | C4 | C5 | Alpha1_0 | Alpha1_1 if value < 0.0 => Err("must be >= 0"),
            RhoModel if !(0.0..1.0).contains(&value) => Err("must satisfy 0 <= rho_model < 1"),
            ReachingSteps if value < 1.0 => Err("must be >= 1"),
            _ => Ok(()),
        }
    }
}

/// A refused parameter set: which parameter(s), which value(s), which rule.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterError {
    /// `name = value` for each parameter the rule involves.
    pub values: Vec<(&'static str, f64)>,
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
    pub fn value(&self, parameter: Parameter) -> f64 {
        match parameter {
            Parameter::A => f64::from(self.a),
            Parameter::B => f64::from(self.b),
            Parameter::K1 => self.k1,
            Parameter::K2 => self.k2,
            Parameter::K3 => self.k3,
            Parameter::LambdaMinInvM => self.lambda_min_inv_m,
            Parameter::LambdaMaxInvM => self.lambda_max_inv_m,
            Parameter::C3 => self.c3,
            Parameter::C4 => self.c4,
            Parameter::C5 => self.c5,
            Parameter::Alpha1_0 => self.alpha1_0,
            Parameter::Alpha1_1 => self.alpha1_1,
            Parameter::Eta => self.eta,
            Parameter::RhoModel => self.rho_model,
            Parameter::ReachingSteps => self.reaching_steps,
            Parameter::LipschitzAcceleration => self.estimation.lipschitz_acceleration,
            Parameter::LipschitzReference => self.estimation.lipschitz_reference,
        }
    }

    /// Sets one parameter after checking the rule that concerns it alone; rules
    /// that tie several parameters together are left to [`Parameters::check`],
    /// so that they may be set one at a time in any order.
    pub fn set(&mut self, parameter: Parameter, value: f64) -> Result<(), ParameterError> {
        parameter.rule(value).map_err(|rule| ParameterError {
            values: vec![(parameter.name(), value)],
            rule,
        })?;
        let integral = value as i32;
        match parameter {
            Parameter::A => self.a = integral,
            Parameter::B => self.b = integral,
            Parameter::K1 => self.k1 = value,
            Parameter::K2 => self.k2 = value,
            Parameter::K3 => self.k3 = value,
            Parameter::LambdaMinInvM => self.lambda_min_inv_m = value,
            Parameter::LambdaMaxInvM => self.lambda_max_inv_m = value,
            Parameter::C3 => self.c3 = value,
            Parameter::C4 => self.c4 = value,
            Parameter::C5 => self.c5 = value,
            Parameter::Alpha1_0 => self.alpha1_0 = value,
            Parameter::Alpha1_1 => self.alpha1_1 = value,
            Parameter::Eta => self.eta = value,
            Parameter::RhoModel => self.rho_model = value,
            Parameter::ReachingSteps => self.reaching_steps = value,
            Parameter::LipschitzAcceleration => self.estimation.lipschitz_acceleration = value,
            Parameter::LipschitzReference => self.estimation.lipschitz_reference = value,
        }
        Ok(())
    }

    /// All rules: each parameter's own, then those that tie parameters together.
    pub fn check(&self) -> Result<(), ParameterError> {
        for parameter in Parameter::ALL {
            let value = self.value(parameter);
            parameter.rule(value).map_err(|rule| ParameterError {
                values: vec![(parameter.name(), value)],
                rule,
            })?;
        }
        let joint = |parameters: &[Parameter], rule| ParameterError {
            values: parameters
                .iter()
                .map(|&p| (p.name(), self.value(p)))
                .collect(),
            rule,
        };
        let (a, b) = (i64::from(self.a), i64::from(self.b));
        if !(a < b && b < 2 * a) {
            return Err(joint(
                &[Parameter::A, Parameter::B],
                "must satisfy a < b < 2a",
            ));
        }
        if self.k2 * self.k3 <= self.k1 {
            return Err(joint(
                &[Parameter::K1, Parameter::K2, Parameter::K3],
                "must satisfy k2 * k3 > k1 (s^3 + k3 s^2 + k2 s + k1 Hurwitz)",
            ));
        }
        if self.lambda_min_inv_m > self.lambda_max_inv_m {
            return Err(joint(
                &[Parameter::LambdaMinInvM, Parameter::LambdaMaxInvM],
                "must satisfy lambda_min_invM <= lambda_max_invM",
            ));
        }
        Ok(())
    }

    /// `mu = 2 / (lmin + lmax)`, the scalar inertia estimate (docs/law.md, eq. 9).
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
