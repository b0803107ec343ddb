//! The sampled law of docs/law.md section 6, one communication step at a time.

use super::coupling::{
    jump_case, AccelerationTaken, Coupling, CouplingInForce, CouplingInference, TorqueChange,
    TorqueHeld,
};
use super::parameters::{
    AccelerationSource, AccelerationTiming, Discretization, Exponents, InertiaEstimate,
    JumpEstimate, ParameterError, Parameters, TorqueOutput,
};
use super::power::signed_powers;
use super::response::TorqueResponse;
use serde::{Deserialize, Serialize};
use std::fmt;

/// What the law reads at the start of a step `t -> t + h`. All slices have length
/// `n`, except `m_hat`: row-major `n x n`, read only with [`InertiaEstimate::Model`].
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    pub t: f64,
    pub q: &'a [f64],
    pub qdot: &'a [f64],
    pub qddot: &'a [f64],
    /// `q''` estimated from `q'`, which the law takes in place of `qddot`
    /// while it infers that `qddot` is not the arm's acceleration
    /// ([`AccelerationSource::Inferred`]).
    pub qddot_estimate: Option<&'a [f64]>,
    pub q_d: &'a [f64],
    pub q_d_dot: &'a [f64],
    pub q_d_ddot: &'a [f64],
    pub q_d_dddot: &'a [f64],
    pub f_hat: &'a [f64],
    pub m_hat: Option<&'a [f64]>,
    /// The torque handed out is ramped over each step at its rate
    /// (first-order hold), as a master shows by reading the rate.
    pub torque_ramped: bool,
}

/// Why a step was refused. The controller's state is then left as it was.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// `h` must be finite and > 0.
    StepSize(f64),
    /// A quantity of the law came out NaN or infinite (inputs too large).
    NonFinite(&'static str),
    /// [`InertiaEstimate::Model`] needs the `M_hat` input.
    MissingNominalInertia,
    /// `M_hat` is not symmetric positive definite.
    NominalInertiaNotPositiveDefinite,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::StepSize(h) => write!(f, "step size h = {h}: must be finite and > 0"),
            StepError::NonFinite(what) => write!(
                f,
                "{what} is not finite: the inputs of this step are too large for the law"
            ),
            StepError::MissingNominalInertia => {
                write!(f, "inertia_estimate = 1 needs the nominal inertia M_hat")
            }
            StepError::NominalInertiaNotPositiveDefinite => write!(
                f,
                "M_hat is not symmetric positive definite (inertia_estimate = 1 needs a nominal inertia matrix)"
            ),
        }
    }
}

impl std::error::Error for StepError {}

/// Everything that evolves from step to step: enough to continue a run
/// bit for bit (the FMU state is built from it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    /// The integral `z` of `psi`, with `z(t0) = 0`.
    pub z: Vec<f64>,
    /// `e''(t0)`, remembered at the first step so that `s(t0) = 0`.
    pub e_ddot_0: Vec<f64>,
    /// The time of the first point, `t0`.
    pub t0: f64,
    /// How long each joint's `e''(t0)` takes to fade out of `s`, in s: 0
    /// (it stays) with the scalar estimate.
    pub fade: Vec<f64>,
    pub started: bool,
    /// The first point's `q`, `q'` and `q''` were all zero: a master that had
    /// not connected its inputs yet, unless the next point is where an arm
    /// at rest there could be a step later (judged at that point).
    pub zero_start: bool,
    /// The torque `v`, integrated from `v' = Mh u + F_hat`.
    pub v: Vec<f64>,
    /// The torque the law hands out: `v`, or with
    /// [`TorqueOutput::HeldMean`] the mean a master holding it should apply.
    pub output: Vec<f64>,
    /// The arm's response to a torque change, identified while the loop runs
    /// (used with [`JumpEstimate::Identified`]).
    pub response: TorqueResponse,
    /// What the master hands the law, inferred from the signals.
    pub coupling: CouplingInference,
}

/// The law's quantities at the start of the last accepted step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// The `q''` the law used: the one given, or for
    /// [`AccelerationTiming::PreviousTorque`] with the `qddot` input the one
    /// given plus [`StepReport::qddot_jump`].
    pub qddot: Vec<f64>,
    /// `Mh^-1 (v_k - v_(k-1))`: the change of `q''` the torque's change at the
    /// step's start makes, as the law estimates it (with
    /// [`JumpEstimate::Identified`] and the scalar `Mh`, through the
    /// identified [`TorqueResponse`] instead of `1 / mu`). Computed for
    /// [`AccelerationTiming::PreviousTorque`] with the `qddot` input, and for
    /// [`AccelerationSource::StepMeans`] (whose next estimate needs it); 0
    /// otherwise.
    pub qddot_jump: Vec<f64>,
    /// With a nominal model and `q''` measured under the torque of the step
    /// that ended (inferred): what `Mh^-1` missed of the arm's last jump,
    /// seen a step late, scaled to the change being corrected and smoothed;
    /// added to [`StepReport::qddot_jump`] (docs/law.md section 9). 0
    /// otherwise.
    pub jump_miss: Vec<f64>,
    /// Which torque the step means showed the arm holding, where the step
    /// aligned `q''` estimated from `q'` with it through the response
    /// identified from `q'` (docs/law.md section 8): corrected to the torque
    /// acting now (the torque handed out), or with what the torque it
    /// computed moves the means by taken out of the next estimate (the
    /// torque of the step, or a ramp).
    pub estimate_aligned: Option<TorqueHeld>,
    pub e: Vec<f64>,
    pub e_dot: Vec<f64>,
    pub e_ddot: Vec<f64>,
    pub psi: Vec<f64>,
    /// The integral sliding variable `s = e'' - phi(t) e''(t0) + z`
    /// (docs/law.md section 4).
    pub s: Vec<f64>,
    pub u0: Vec<f64>,
    pub u: Vec<f64>,
    /// `v' = Mh u + F_hat`, held over the step: `v(t + h) = v(t) + h v'`.
    pub vdot: Vec<f64>,
    /// The equivalent disturbance `w` of `s' = u1 + w` as estimated for this
    /// step ([`Discretization::Predictive`]; 0 otherwise).
    pub disturbance: Vec<f64>,
    /// The step's size.
    pub h: f64,
    /// The torque at the start of the step.
    pub v_start: Vec<f64>,
    /// The torque handed out at the start of the step.
    pub output_start: Vec<f64>,
    /// Its rate handed out there ([`Controller::torque_rate`]).
    pub rate_start: Vec<f64>,
    /// A master read that rate ([`Measurement::torque_ramped`]).
    pub torque_ramped: bool,
    pub e_norm: f64,
    pub s_norm: f64,
    /// Joints whose torque ended the step at its limit.
    pub saturated: usize,
    /// The bound `E` of (5).
    pub bound_e: f64,
    pub beta: f64,
    pub kappa: f64,
}

impl StepReport {
    fn zeros(n: usize) -> Self {
        StepReport {
            qddot: vec![0.0; n],
            qddot_jump: vec![0.0; n],
            jump_miss: vec![0.0; n],
            estimate_aligned: None,
            e: vec![0.0; n],
            e_dot: vec![0.0; n],
            e_ddot: vec![0.0; n],
            psi: vec![0.0; n],
            s: vec![0.0; n],
            u0: vec![0.0; n],
            u: vec![0.0; n],
            vdot: vec![0.0; n],
            disturbance: vec![0.0; n],
            h: 0.0,
            v_start: vec![0.0; n],
            output_start: vec![0.0; n],
            rate_start: vec![0.0; n],
            torque_ramped: false,
            e_norm: 0.0,
            s_norm: 0.0,
            saturated: 0,
            bound_e: 0.0,
            beta: 0.0,
            kappa: 0.0,
        }
    }

    /// Which quantity of a step found not finite to name in the error.
    #[cold]
    fn first_non_finite(&self) -> &'static str {
        let vectors: [(&'static str, &[f64]); 4] = [
            ("psi", &self.psi),
            ("s", &self.s),
            ("u", &self.u),
            ("v'", &self.vdot),
        ];
        vectors
            .iter()
            .find(|(_, xs)| !all_finite(xs))
            .map_or("kappa", |(name, _)| *name)
    }
}

/// Whether every value is finite. In integer arithmetic without an early exit,
/// so that the check runs in SIMD lanes: an exponent field of all ones
/// (infinite or NaN) carries into the sign bit when 2^52 is added to it.
pub fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff << 52;
    let carries = values.iter().fold(0u64, |carries, x| {
        carries | ((x.to_bits() & EXPONENT) + (1 << 52))
    });
    carries >> 63 == 0
}

pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|xi| xi * xi).sum::<f64>().sqrt()
}

/// `torque` clamped to `|torque| <= limit`, or as it is for `limit = 0`
/// (none). Limits are >= 0 (checked when set), so max/min is a clamp.
fn within(limit: f64, torque: f64) -> f64 {
    if limit > 0.0 {
        torque.max(-limit).min(limit)
    } else {
        torque
    }
}

/// Whether the law identifies the arm's response from `q'` alone: the
/// scalar `Mh`, the source inferred and found to be `q'`, the jump told to be
/// identified.
fn identifies_from_means(p: &Parameters, source: AccelerationSource) -> bool {
    p.inertia_estimate == InertiaEstimate::Scalar
        && p.estimation.acceleration == AccelerationSource::Inferred
        && source == AccelerationSource::StepMeans
        && p.jump_estimate == JumpEstimate::Identified
}

/// The gain of the predictive rule's disturbance estimate for the bound
/// `||R - I|| <= rho` (docs/law.md section 10): stable for every `R` the
/// bound allows, with a margin.
fn disturbance_gain(rho: f64) -> f64 {
    if rho <= 0.0 {
        1.0
    } else {
        ((1.0 - rho) / (2.0 * rho)).min(1.0)
    }
}

/// The predictive rule's disturbance gain, at most, while `q''` is estimated
/// from `q'`: the revealed `w` is a difference quotient of `s` and carries
/// the estimate's error divided by `h`, so it is averaged over about twenty
/// steps.
const ESTIMATED_DISTURBANCE_GAIN: f64 = 0.05;

/// How far, in rad (or m), the point after a start of zeros may be from
/// where an arm at rest at 0 could be a step later (`h q' / 2`, up to the
/// trapezoid rule's `O(h^3)` error) before the law starts over from it.
const AT_REST_TOLERANCE: f64 = 1e-6;

/// The steps the implicit rule reaches `s = 0` over, at least, while the
/// inferred source has the law estimate `q''` from `q'`: the estimate is half
/// a step old, and a deadbeat reach on it rings on arms of many joints. A
/// slower one rings too, at a few Hz, where the torque is too smooth for the
/// step means to show which torque the arm holds (an arm started at the
/// torque that holds it): `mu I` already reaches the heavy joints many
/// times slower than told.
const ESTIMATED_REACHING_STEPS: f64 = 2.0;

/// The points over which the reach falls from [`ESTIMATED_REACHING_STEPS`]
/// to the one told once the estimate is aligned with the torque the arm
/// holds: at once, the `s` the slower reach left would be taken out in a few
/// steps of several N m.
const ALIGNED_REACH_RAMP: f64 = 100.0;

/// The same for the predictive rule, whose disturbance estimate, averaged
/// over [`ESTIMATED_DISTURBANCE_GAIN`]'s twenty steps, lags `w`: reached
/// faster, `s` rings against that lag.
const ESTIMATED_PREDICTIVE_REACHING_STEPS: f64 = 8.0;

/// How long, in s, a nominal model takes `e''(t0)` out of `s` at most
/// where that takes [`FADE_GENTLE_STEP`] a step or less out of every
/// joint's torque (docs/law.md section 4): an arm whose start torque does
/// not cancel the disturbance starts with the acceleration that torque
/// leaves, which the sliding chain would otherwise carry into the error.
const START_FADE: f64 = 0.05;

/// The torque, in N m (N for a prismatic joint), a fade of up to
/// [`START_FADE`] takes out of a joint's torque per step: a light joint's
/// `e''(t0)`, which moves the torques little, fades within a few steps.
const FADE_GENTLE_STEP: f64 = 0.02;

/// The torque a longer fade takes out per step: a start far from the
/// torque the arm needs (a master that starts every connection at 0)
/// fades for longer.
const FADE_TORQUE_STEP: f64 = 0.25;

/// The smoothing gain of [`StepReport::jump_miss`]: about ten steps.
const JUMP_MISS_GAIN: f64 = 0.1;

/// The finite-time controller for `n` joints. Allocates at construction only.
#[derive(Debug, Clone)]
pub struct Controller {
    n: usize,
    parameters: Parameters,
    mu: f64,
    rho: f64,
    state: ControllerState,
    /// The last accepted step's report, and the one the next step fills in:
    /// accepting a step flips `current` instead of moving either.
    reports: [StepReport; 2],
    current: usize,
    /// `(e'', e', e)` of every joint, and their signed powers.
    power_bases: Vec<f64>,
    powers: Vec<f64>,
    /// `(alpha3, alpha2, alpha1)` for each block of `powers`.
    power_exponents: Vec<f64>,
    /// `|v_i| <= torque_limits[i]`; 0 for no limit.
    torque_limits: Vec<f64>,
    cholesky_scratch: Vec<f64>,
    /// `1 / (1 - rho)`, the factor of the robust gain (10).
    robust_scale: f64,
    /// The response as the step being evaluated leaves it, taken into the
    /// state when the step is accepted (`response_observed`).
    response_next: TorqueResponse,
    response_observed: bool,
    response_scratch: Vec<f64>,
    /// `s` predicted over the steps the rule reaches over
    /// ([`Discretization::Predictive`]), and the gain of its disturbance
    /// estimate for a measured `q''`.
    predicted: Vec<f64>,
    disturbance_gain: f64,
    /// The change of the torque handed out at the step's start.
    applied_change: Vec<f64>,
    /// The torque the arm held as it reached the step's start, and its jump
    /// there ([`jump_from_the_ramp`]).
    torque_before_jump: Vec<f64>,
    torque_jump: Vec<f64>,
    /// `z` as it was, while a step that starts the law over is evaluated.
    z_before_start: Vec<f64>,
    /// `Mh^-1` times the torque's change at the last point, then at this
    /// one: the jumps the inference checks each step against.
    nominal_jumps: Vec<f64>,
    /// The inference as the step being evaluated leaves it, taken into the
    /// state when the step is accepted.
    coupling_next: CouplingInference,
}

impl Controller {
    /// Checks the parameters and starts with `v = v_start`, `z = 0`.
    pub fn new(parameters: &Parameters, v_start: &[f64]) -> Result<Self, ParameterError> {
        parameters.check()?;
        let n = v_start.len();
        assert!(n >= 1, "a controller needs at least one joint");
        let exponents = Exponents::from_pair(parameters.a, parameters.b);
        let mut controller = Controller {
            n,
            parameters: parameters.clone(),
            mu: parameters.mu(),
            rho: parameters.rho(),
            robust_scale: 1.0 / (1.0 - parameters.rho()),
            state: ControllerState {
                z: vec![0.0; n],
                e_ddot_0: vec![0.0; n],
                t0: 0.0,
                fade: vec![0.0; n],
                started: false,
                zero_start: false,
                v: v_start.to_vec(),
                output: v_start.to_vec(),
                response: TorqueResponse::new(n, parameters.mu()),
                coupling: CouplingInference::new(n),
            },
            reports: [StepReport::zeros(n), StepReport::zeros(n)],
            current: 0,
            power_bases: vec![0.0; 3 * n],
            powers: vec![0.0; 3 * n],
            power_exponents: [exponents.alpha3, exponents.alpha2, exponents.alpha1]
                .iter()
                .flat_map(|&g| std::iter::repeat_n(g, n))
                .collect(),
            cholesky_scratch: vec![0.0; n * n],
            torque_limits: vec![0.0; n],
            response_next: TorqueResponse::new(n, parameters.mu()),
            response_observed: false,
            response_scratch: vec![0.0; 6 * n],
            predicted: vec![0.0; n],
            disturbance_gain: disturbance_gain(parameters.rho()),
            applied_change: vec![0.0; n],
            torque_before_jump: vec![0.0; n],
            torque_jump: vec![0.0; n],
            z_before_start: vec![0.0; n],
            nominal_jumps: vec![0.0; 2 * n],
            coupling_next: CouplingInference::new(n),
        };
        controller.reports[0].v_start.copy_from_slice(v_start);
        controller.reports[0].output_start.copy_from_slice(v_start);
        Ok(controller)
    }

    pub fn dof(&self) -> usize {
        self.n
    }

    /// Actuator limits `|v_i| <= limits[i]` (0: none). The torque state itself is
    /// held at the limit (no wind-up) and `v'` of the step is the rate actually
    /// applied, so a first-order hold ramps to the limited torque.
    pub fn set_torque_limits(&mut self, limits: &[f64]) -> Result<(), ParameterError> {
        assert_eq!(limits.len(), self.n, "one torque limit per joint");
        for (i, &limit) in limits.iter().enumerate() {
            if !(limit.is_finite() && limit >= 0.0) {
                return Err(ParameterError {
                    values: vec![("torque_limit", limit)],
                    rule: "must be a finite number >= 0 (0: no limit)",
                });
            }
            let start = self.state.v[i];
            if limit > 0.0 && start.abs() > limit {
                return Err(ParameterError {
                    values: vec![("v_start", start), ("torque_limit", limit)],
                    rule: "the torque at the start must lie within its limit",
                });
            }
        }
        self.torque_limits.copy_from_slice(limits);
        Ok(())
    }

    pub fn parameters(&self) -> &Parameters {
        &self.parameters
    }

    pub fn mu(&self) -> f64 {
        self.mu
    }

    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The torque handed out now (after the last accepted step): `v`, or
    /// with [`TorqueOutput::HeldMean`] the torque to hold over the next step.
    pub fn torque(&self) -> &[f64] {
        &self.state.output
    }

    pub fn report(&self) -> &StepReport {
        &self.reports[self.current]
    }

    pub fn state(&self) -> &ControllerState {
        &self.state
    }

    /// What the master hands the law, as last inferred.
    pub fn coupling(&self) -> Coupling {
        self.state.coupling.verdict()
    }

    /// The acceleration source and timing in force: the declared ones, or
    /// what the inference says where they ask for it.
    pub fn acceleration_in_force(&self) -> (AccelerationSource, AccelerationTiming) {
        self.coupling().resolve(
            self.parameters.estimation.acceleration,
            self.parameters.acceleration_timing,
        )
    }

    /// The torque output in force: the declared one, or what the inference
    /// says where it asks for it.
    pub fn torque_output_in_force(&self) -> TorqueOutput {
        self.coupling().torque_output(
            self.parameters.torque_output,
            self.parameters.inertia_estimate,
            self.report().torque_ramped,
        )
    }

    /// The rate of joint `i`'s torque output, for a master that ramps it:
    /// the last step's `v'`, or 0 where the output is a mean to hold.
    pub fn torque_rate(&self, i: usize) -> f64 {
        if self.torque_output_in_force().hands_out_a_rate() {
            self.report().vdot[i]
        } else {
            0.0
        }
    }

    /// How the last step took `q''`.
    pub fn acceleration_taken(&self) -> AccelerationTaken {
        match self.report().estimate_aligned {
            Some(TorqueHeld::HandedOut) => return AccelerationTaken::EstimatedAndCorrected,
            Some(_) => return AccelerationTaken::EstimatedWithItsJumps,
            None => {}
        }
        let (source, timing) = self.acceleration_in_force();
        AccelerationTaken::of(source, timing)
    }

    /// How the last step took `q''` and which torque it handed out.
    pub fn coupling_in_force(&self) -> CouplingInForce {
        CouplingInForce {
            acceleration: self.acceleration_taken(),
            torque_output: self.torque_output_in_force(),
        }
    }

    /// Whether the FMU works out its coupling and has seen evidence of it.
    pub fn coupling_inferred(&self) -> bool {
        self.infers() && self.state.coupling.decided()
    }

    fn infers(&self) -> bool {
        let p = &self.parameters;
        p.estimation.acceleration == AccelerationSource::Inferred
            || p.acceleration_timing == AccelerationTiming::Inferred
            || (p.inertia_estimate == InertiaEstimate::Model
                && (p.torque_output == TorqueOutput::Inferred
                    || p.discretization == Discretization::Inferred))
    }

    /// Restores a state taken from a controller with the same parameters and `n`.
    pub fn restore(&mut self, state: ControllerState, report: StepReport) {
        assert_eq!(
            state.v.len(),
            self.n,
            "state is for another number of joints"
        );
        self.state = state;
        self.reports[self.current] = report;
    }

    /// One step `t -> t + h` from the inputs at `t`: on success `v` and `z` advance
    /// and [`Controller::report`] describes the step; on error nothing changes.
    pub fn step(&mut self, m: &Measurement, h: f64) -> Result<(), StepError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::StepSize(h));
        }
        self.check_lengths(m);
        let starts_over = self.starts_over(m);
        if starts_over {
            self.z_before_start.copy_from_slice(&self.state.z);
            self.state.z.fill(0.0);
            self.state.started = false;
        }
        if let Err(error) = self.evaluate(m, h) {
            if starts_over {
                self.state.z.copy_from_slice(&self.z_before_start);
                self.state.started = true;
            }
            return Err(error);
        }
        self.current = 1 - self.current;
        if self.response_observed {
            std::mem::swap(&mut self.state.response, &mut self.response_next);
        }
        if self.infers() {
            std::mem::swap(&mut self.state.coupling, &mut self.coupling_next);
        }
        let ahead = match self.torque_output_in_force() {
            TorqueOutput::HeldMean => 0.5 * h,
            TorqueOutput::StepMean => -0.5 * h,
            TorqueOutput::Reached | TorqueOutput::Inferred => 0.0,
        };
        let nominal = match self.parameters.inertia_estimate {
            InertiaEstimate::Model => m.m_hat,
            InertiaEstimate::Scalar => None,
        };
        let state = &mut self.state;
        let report = &mut self.reports[self.current];
        if !state.started {
            state.e_ddot_0.copy_from_slice(&report.e_ddot);
            state.t0 = m.t;
            for (i, fade) in state.fade.iter_mut().enumerate() {
                *fade = fade_duration(nominal, &report.e_ddot, i, h);
            }
            // Set at the first point; judged at the next (starts_over).
            state.zero_start =
                !starts_over && m.q.iter().chain(m.qdot).chain(m.qddot).all(|&x| x == 0.0);
            state.started = true;
        } else {
            state.zero_start = false;
        }
        let mut saturated = 0;
        for (((v, z), (vdot, psi)), &limit) in state
            .v
            .iter_mut()
            .zip(state.z.iter_mut())
            .zip(report.vdot.iter_mut().zip(&report.psi))
            .zip(&self.torque_limits)
        {
            let unlimited = *v + h * *vdot;
            let limited = within(limit, unlimited);
            if limited != unlimited {
                saturated += 1;
                *vdot = (limited - *v) / h;
            }
            *v = limited;
            *z += h * psi;
        }
        for (((output, v), vdot), &limit) in state
            .output
            .iter_mut()
            .zip(&state.v)
            .zip(&report.vdot)
            .zip(&self.torque_limits)
        {
            *output = within(limit, v + ahead * vdot);
        }
        report.saturated = saturated;
        self.record_means_jump();
        Ok(())
    }

    /// Where the arm holds over each step the torque computed in it, or a
    /// master ramps it, the torque this step computed moves the next step's
    /// mean: its response, into the report's `qddot_jump`, is what the next
    /// estimate takes out of the means' change (docs/law.md section 8).
    fn record_means_jump(&mut self) {
        let report = &mut self.reports[self.current];
        let Some(held @ (TorqueHeld::OfTheStep | TorqueHeld::Ramped | TorqueHeld::Extrapolated)) =
            report.estimate_aligned
        else {
            return;
        };
        let response = &self.state.response;
        for ((jump, y), y_before) in report
            .qddot_jump
            .iter_mut()
            .zip(&self.state.output)
            .zip(&report.output_start)
        {
            *jump = y - y_before;
        }
        response.change_between_means(held, &mut report.qddot_jump);
        let p = &self.parameters;
        response.respond(
            held,
            &mut report.qddot_jump,
            self.mu,
            (p.lambda_min_inv_m, p.lambda_max_inv_m),
            &mut self.response_scratch,
        );
    }

    /// After a start of zeros, a point no arm at rest at 0 could reach in a
    /// step: the start was not the arm's (fmpy's SSP runner and cofmpy start
    /// every connection at 0), and the law starts over from this point, with
    /// `s = 0` and `z = 0` here, from the torque it handed out.
    fn starts_over(&self, m: &Measurement) -> bool {
        let h = self.reports[self.current].h;
        self.state.started
            && self.state.zero_start
            && m.q
                .iter()
                .zip(m.qdot)
                .any(|(q, qdot)| (q - 0.5 * h * qdot).abs() > AT_REST_TOLERANCE)
    }

    fn check_lengths(&self, m: &Measurement) {
        let n = self.n;
        for (name, xs) in [
            ("q", m.q),
            ("qdot", m.qdot),
            ("qddot", m.qddot),
            ("q_d", m.q_d),
            ("q_d_dot", m.q_d_dot),
            ("q_d_ddot", m.q_d_ddot),
            ("q_d_dddot", m.q_d_dddot),
            ("F_hat", m.f_hat),
        ] {
            assert_eq!(xs.len(), n, "measurement {name} has the wrong length");
        }
        if let Some(m_hat) = m.m_hat {
            assert_eq!(m_hat.len(), n * n, "M_hat must have n * n entries");
        }
        if let Some(estimate) = m.qddot_estimate {
            assert_eq!(
                estimate.len(),
                n,
                "measurement qddot_estimate has the wrong length"
            );
        }
    }

    /// Sections 4-6 into the report after the current one, from the committed
    /// state. Each loop over the joints does all the work of its stage (norms
    /// and the finiteness check are accumulated in it, norms in the order
    /// `norm` sums them), so that one step walks the inputs three times.
    fn evaluate(&mut self, m: &Measurement, h: f64) -> Result<(), StepError> {
        let infers = self.infers();
        let rate_handed_out = self.torque_output_in_force().hands_out_a_rate();
        let p = &self.parameters;
        let n = self.n;
        let state = &self.state;
        let (first, second) = self.reports.split_at_mut(1);
        let (last, r) = if self.current == 0 {
            (&first[0], &mut second[0])
        } else {
            (&second[0], &mut first[0])
        };
        let m_hat = match p.inertia_estimate {
            InertiaEstimate::Scalar => None,
            InertiaEstimate::Model => {
                let m_hat = m.m_hat.ok_or(StepError::MissingNominalInertia)?;
                if !is_symmetric_positive_definite(m_hat, n, &mut self.cholesky_scratch) {
                    return Err(StepError::NominalInertiaNotPositiveDefinite);
                }
                Some(m_hat)
            }
        };
        let applied = &mut self.applied_change[..n];
        for ((a, y), y_before) in applied
            .iter_mut()
            .zip(&state.output)
            .zip(&last.output_start)
        {
            *a = if state.started { y - y_before } else { 0.0 };
        }
        let (before_jump, torque_jump) = (
            &mut self.torque_before_jump[..n],
            &mut self.torque_jump[..n],
        );
        jump_from_the_ramp(
            last,
            &state.output,
            m.torque_ramped,
            before_jump,
            torque_jump,
        );
        if !state.started {
            torque_jump.fill(0.0);
        }
        let (before_jump, torque_jump) = (&*before_jump, &*torque_jump);
        let coupling = if infers {
            let next = &mut self.coupling_next;
            next.copy_from(&state.coupling);
            let nominal_jumps = match m_hat {
                Some(_) => {
                    let (before, now) = self.nominal_jumps[..2 * n].split_at_mut(n);
                    before.copy_from_slice(next.last_change());
                    now.copy_from_slice(torque_jump);
                    cholesky_solve(&self.cholesky_scratch, n, before);
                    cholesky_solve(&self.cholesky_scratch, n, now);
                    Some([&*before, &*now])
                }
                None => None,
            };
            let change = TorqueChange {
                torque: torque_jump,
                nominal_jumps,
                ramped: m.torque_ramped,
            };
            next.observe(&m.qdot[..n], &m.qddot[..n], &change, h, p.lambda_min_inv_m);
            next.verdict()
        } else {
            Coupling::START
        };
        let (source, timing) = coupling.resolve(p.estimation.acceleration, p.acceleration_timing);
        let torque_output =
            coupling.torque_output(p.torque_output, p.inertia_estimate, m.torque_ramped);
        let discretization = coupling.discretization(p.discretization, p.inertia_estimate);
        // Once the step means show which torque the arm holds over each
        // step, the estimate is aligned with it: where the torque handed out
        // and no master ramps it, corrected to the torque acting now as a
        // measured q'' is; where the torque of the step, or a ramp a master
        // that reads the torque's rate makes, the next estimate takes out
        // what the torque this step computes moves the means by (record_means_jump).
        // No longer a step behind, the law reaches as told.
        let identifies_from_means = identifies_from_means(p, source);
        let aligned = state.response.means_timing().filter(|&held| {
            let ramps = matches!(held, TorqueHeld::Ramped | TorqueHeld::Extrapolated);
            identifies_from_means && ramps == m.torque_ramped
        });
        r.estimate_aligned = aligned;
        let corrects_estimate = aligned == Some(TorqueHeld::HandedOut);
        let reaching_steps = match (p.estimation.acceleration, source, discretization) {
            _ if aligned.is_some() => {
                let since = f64::from(state.response.points_since_timing_found());
                let left = (1.0 - since / ALIGNED_REACH_RAMP).max(0.0);
                let told = p.reaching_steps;
                told + left * (ESTIMATED_REACHING_STEPS - told).max(0.0)
            }
            (
                AccelerationSource::Inferred,
                AccelerationSource::StepMeans,
                Discretization::Predictive,
            ) => p.reaching_steps.max(ESTIMATED_PREDICTIVE_REACHING_STEPS),
            (AccelerationSource::Inferred, AccelerationSource::StepMeans, _) => {
                p.reaching_steps.max(ESTIMATED_REACHING_STEPS)
            }
            _ => p.reaching_steps,
        };
        let given = match (source, m.qddot_estimate) {
            (AccelerationSource::Input, _) | (_, None) => m.qddot,
            (_, Some(estimate)) => estimate,
        };
        let used_qddot = &mut r.qddot[..n];
        used_qddot.copy_from_slice(&given[..n]);
        // A measured acceleration is corrected to the torque v the law
        // reached, from the torque it was measured under. The step means
        // give the one before the torque's change, whatever
        // acceleration_timing says: a nominal model corrects them from the
        // torque handed out over the step that ended; the scalar Mh is too
        // far from M^-1 to, the response identified from q' is not.
        let measured_under = match (source, timing, torque_output) {
            (AccelerationSource::Input, AccelerationTiming::PreviousTorque, _) => Some(before_jump),
            (
                AccelerationSource::Input,
                AccelerationTiming::Current,
                TorqueOutput::HeldMean | TorqueOutput::StepMean,
            ) => Some(&state.output[..]),
            (AccelerationSource::StepMeans, _, _) if m_hat.is_some() || corrects_estimate => {
                Some(&last.output_start[..])
            }
            _ => None,
        };
        let corrects = measured_under.is_some();
        // The arm's own jump shows in the residual over the step that
        // ended, where the coupling's evidence records the points, as the
        // case in force predicts it from Mh^-1 d (jump_case): 2 r / sign.
        let jump_seen = (infers
            && m_hat.is_some()
            && state.started
            && state.coupling.recorded()
            && source == AccelerationSource::Input)
            .then(|| jump_case(timing, coupling.held))
            .flatten();
        if jump_seen.is_none() {
            r.jump_miss[..n].fill(0.0);
        }
        let jump = &mut r.qddot_jump[..n];
        self.response_observed = false;
        // The step means' next estimate needs the jump at this instant, also
        // while the inference takes the input (it may not be next step).
        let estimates = source == AccelerationSource::StepMeans
            || p.estimation.acceleration == AccelerationSource::Inferred;
        if state.started && (corrects || estimates) {
            // The torque handed out changed by y_k - y_(k-1) at this instant,
            // and the acceleration measured under it differs from the one
            // under v by M^-1 (v - y): both estimated with Mh^-1, or with the
            // scalar Mh through the identified response.
            match measured_under {
                Some(under) => {
                    for ((c, v), y) in jump.iter_mut().zip(&state.v).zip(under) {
                        *c = v - y;
                    }
                }
                None => jump.copy_from_slice(applied),
            }
            match m_hat {
                Some(_) => {
                    // The miss seen along the last change or this one is
                    // carried to v - y in the ratio of the two changes.
                    let tracked = jump_seen.map(|(at, sign)| {
                        let seen_change = [state.coupling.last_change(), torque_jump][at];
                        (at, sign, change_ratio(jump, seen_change))
                    });
                    cholesky_solve(&self.cholesky_scratch, n, jump);
                    if let Some((at, sign, scale)) = tracked {
                        let nominal = &self.nominal_jumps[at * n..(at + 1) * n];
                        for (i, (miss, c)) in
                            r.jump_miss[..n].iter_mut().zip(jump.iter_mut()).enumerate()
                        {
                            let seen = sign
                                * state.coupling.arm_jump(&m.qdot[..n], &m.qddot[..n], i)
                                - nominal[i];
                            let before = last.jump_miss[i];
                            *miss = before + JUMP_MISS_GAIN * (scale * seen - before);
                            *c += *miss;
                        }
                    }
                }
                // The response learns from q'' where it is measured and the
                // step corrects it, from q' alone where it is estimated (and
                // corrected only once the means show the torque handed out).
                None if identifies_from_means
                    || (corrects && p.jump_estimate == JumpEstimate::Identified) =>
                {
                    let (next, scratch) = (&mut self.response_next, &mut self.response_scratch);
                    next.copy_from(&state.response);
                    if identifies_from_means {
                        next.observe_means(m.t, &m.qdot[..n], applied, h, m.torque_ramped, scratch);
                    } else {
                        next.observe(&m.qdot[..n], &m.qddot[..n], torque_jump, h, scratch);
                    }
                    if corrects {
                        let bounds = (p.lambda_min_inv_m, p.lambda_max_inv_m);
                        next.respond(TorqueHeld::HandedOut, jump, self.mu, bounds, scratch);
                    } else {
                        jump.iter_mut().for_each(|c| *c /= self.mu);
                    }
                    self.response_observed = true;
                }
                None => jump.iter_mut().for_each(|c| *c /= self.mu),
            }
        } else {
            jump.fill(0.0);
        }
        if corrects {
            for (a, c) in used_qddot.iter_mut().zip(jump.iter()) {
                *a += c;
            }
        }
        // Slices bound once: the loops below then index nothing out of range and
        // reload no vector pointer.
        let (e, e_dot, e_ddot) = (&mut r.e[..n], &mut r.e_dot[..n], &mut r.e_ddot[..n]);
        let (bases_ddot, rest) = self.power_bases.split_at_mut(n);
        let (bases_dot, rest) = rest.split_at_mut(n);
        let bases_e = &mut rest[..n];
        let (q, qdot, qddot) = (&m.q[..n], &m.qdot[..n], &r.qddot[..n]);
        let (q_d, q_d_dot, q_d_ddot) = (&m.q_d[..n], &m.q_d_dot[..n], &m.q_d_ddot[..n]);
        let f_hat = &m.f_hat[..n];
        let (mut speed_squared, mut acceleration_squared) = (0.0, 0.0);
        let (mut f_hat_squared, mut e_squared) = (0.0, 0.0);
        for i in 0..n {
            e[i] = q[i] - q_d[i];
            e_dot[i] = qdot[i] - q_d_dot[i];
            e_ddot[i] = qddot[i] - q_d_ddot[i];
            bases_e[i] = e[i];
            bases_dot[i] = e_dot[i];
            bases_ddot[i] = e_ddot[i];
            speed_squared += qdot[i] * qdot[i];
            acceleration_squared += qddot[i] * qddot[i];
            f_hat_squared += f_hat[i] * f_hat[i];
            e_squared += e[i] * e[i];
        }
        signed_powers(&self.power_bases, &self.power_exponents, &mut self.powers);
        let (powers_ddot, rest) = self.powers.split_at(n);
        let (powers_dot, rest) = rest.split_at(n);
        let powers_e = &rest[..n];
        let (psi, s, u0) = (&mut r.psi[..n], &mut r.s[..n], &mut r.u0[..n]);
        let q_d_dddot = &m.q_d_dddot[..n];
        let (mut s_squared, mut u0_squared) = (0.0, 0.0);
        let mut finite = true;
        // Scalars read into locals: the stores into the report's vectors could
        // alias them for all the compiler knows, and it would reload them.
        let (k1, k2, k3, started, mu) = (p.k1, p.k2, p.k3, state.started, self.mu);
        let (z, e_ddot_0, fade) = (&state.z[..n], &state.e_ddot_0[..n], &state.fade[..n]);
        let elapsed = if started { m.t - state.t0 } else { 0.0 };
        for i in 0..n {
            psi[i] = k3 * powers_ddot[i] + k2 * powers_dot[i] + k1 * powers_e[i];
            let (start, fade) = if started {
                (e_ddot_0[i], fade[i])
            } else {
                (e_ddot[i], fade_duration(m_hat, e_ddot, i, h))
            };
            let (weight, weight_rate) = start_weight(fade, elapsed);
            s[i] = e_ddot[i] - weight * start + z[i];
            u0[i] = q_d_dddot[i] - psi[i] + weight_rate * start;
            s_squared += s[i] * s[i];
            u0_squared += u0[i] * u0[i];
            finite &= psi[i].is_finite() & s[i].is_finite();
        }
        let speed = speed_squared.sqrt();
        r.bound_e = p.c3 * speed * acceleration_squared.sqrt()
            + p.c4 * speed * speed * speed
            + p.c5 * speed
            + p.alpha1_0
            + p.alpha1_1 * m.t;
        r.beta = p.lambda_max_inv_m * (f_hat_squared.sqrt() + r.bound_e);
        r.kappa = (self.rho * u0_squared.sqrt() + r.beta + p.eta) * self.robust_scale;
        r.e_norm = e_squared.sqrt();
        r.s_norm = s_squared.sqrt();

        // The gain on s: kappa / ||s||, capped by the implicit rule at
        // 1 / (reaching_steps h) (that is, min(kappa, ||s|| / (reaching_steps h)) / ||s||;
        // in this form the two divisions do not wait for each other).
        r.h = h;
        let disturbance = &mut r.disturbance[..n];
        let predicted = &mut self.predicted[..n];
        let mut predicted_norm = r.s_norm;
        if discretization == Discretization::Predictive {
            // Over the last step s changed by h (u1 + w): what it did beyond
            // u1 is w, smoothed with a gain the bound rho keeps stable.
            let gain = match source {
                AccelerationSource::Input => self.disturbance_gain,
                _ => self.disturbance_gain.min(ESTIMATED_DISTURBANCE_GAIN),
            };
            let mut squared = 0.0;
            for i in 0..n {
                let revealed = if state.started && last.h > 0.0 {
                    (s[i] - last.s[i]) / last.h - (last.u[i] - last.u0[i])
                } else {
                    0.0
                };
                disturbance[i] = last.disturbance[i] + gain * (revealed - last.disturbance[i]);
                // Predicted over the steps u1 reaches over, u1 cancels w.
                predicted[i] = s[i] + reaching_steps * h * disturbance[i];
                squared += predicted[i] * predicted[i];
            }
            predicted_norm = squared.sqrt();
        }
        let unit_gain = if predicted_norm == 0.0 {
            0.0
        } else {
            let gain = r.kappa / predicted_norm;
            match discretization {
                Discretization::Explicit => gain,
                _ => gain.min(1.0 / (reaching_steps * h)),
            }
        };
        // The implicit rule acts on s, or on its prediction.
        let s: &[f64] = if discretization == Discretization::Predictive {
            predicted
        } else {
            s
        };
        let (u, vdot, v_start) = (&mut r.u[..n], &mut r.vdot[..n], &mut r.v_start[..n]);
        let v = &state.v[..n];
        r.output_start[..n].copy_from_slice(&state.output[..n]);
        if rate_handed_out {
            r.rate_start[..n].copy_from_slice(&last.vdot[..n]);
        } else {
            r.rate_start[..n].fill(0.0);
        }
        r.torque_ramped = m.torque_ramped;
        match p.inertia_estimate {
            InertiaEstimate::Scalar => {
                for i in 0..n {
                    u[i] = u0[i] - unit_gain * s[i];
                    vdot[i] = mu * u[i] + f_hat[i];
                    v_start[i] = v[i];
                    finite &= u[i].is_finite() & vdot[i].is_finite();
                }
            }
            InertiaEstimate::Model => {
                let m_hat = m_hat.ok_or(StepError::MissingNominalInertia)?;
                for i in 0..n {
                    u[i] = u0[i] - unit_gain * s[i];
                    v_start[i] = v[i];
                }
                for (i, row) in m_hat.chunks_exact(n).enumerate() {
                    let mhat_u: f64 = row.iter().zip(&*u).map(|(mij, uj)| mij * uj).sum();
                    vdot[i] = mhat_u + f_hat[i];
                    finite &= u[i].is_finite() & vdot[i].is_finite();
                }
            }
        }
        if finite && r.kappa.is_finite() {
            Ok(())
        } else {
            Err(StepError::NonFinite(r.first_non_finite()))
        }
    }
}

/// How long `joint`'s `e''(t0)` fades out of `s` (docs/law.md section 4),
/// from the nominal inertia `m_hat` at the first point: as fast as
/// [`FADE_GENTLE_STEP`] a step allows, over two steps at least and
/// [`START_FADE`] at most, or longer where its part of `Mh e''(t0)` would
/// take more than [`FADE_TORQUE_STEP`] a step out of a joint's torque; 0
/// (no fade) with the scalar estimate.
fn fade_duration(m_hat: Option<&[f64]>, e_ddot_0: &[f64], joint: usize, h: f64) -> f64 {
    let Some(m_hat) = m_hat else {
        return 0.0;
    };
    let n = e_ddot_0.len();
    // The joint's column of `Mh`, read as its row: `Mh` is symmetric.
    let largest_coupling = m_hat[joint * n..(joint + 1) * n]
        .iter()
        .fold(0.0, |largest: f64, m| largest.max(m.abs()));
    let torque = largest_coupling * e_ddot_0[joint].abs();
    let gentle = START_FADE.min(h * torque / FADE_GENTLE_STEP);
    (2.0 * h).max(gentle).max(h * torque / FADE_TORQUE_STEP)
}

/// The weight `phi` of `e''(t0)` in `s` at `elapsed` s after the first
/// point, and its rate: falling from 1 to 0 over `fade` s, or 1 throughout
/// for `fade = 0`.
fn start_weight(fade: f64, elapsed: f64) -> (f64, f64) {
    if fade == 0.0 {
        (1.0, 0.0)
    } else if elapsed < fade {
        (1.0 - elapsed / fade, -1.0 / fade)
    } else {
        (0.0, 0.0)
    }
}

/// How many times the torque's last change `before` the change `now` is,
/// along `before` (`now . before / |before|^2`), kept within [-2, 2]: a
/// model's miss along `before` is carried over to `now` in that ratio.
fn change_ratio(now: &[f64], before: &[f64]) -> f64 {
    let along: f64 = now.iter().zip(before).map(|(a, b)| a * b).sum();
    let size: f64 = before.iter().map(|b| b * b).sum();
    if size > 0.0 {
        (along / size).clamp(-2.0, 2.0)
    } else {
        0.0
    }
}

/// The torque the arm held as it reached this point, and the jump from it
/// to `output`, handed out here: the torque handed out at the last point,
/// continued at the rate handed out with it where a master ramps the torque
/// (`ramped`), so that only a departure from the ramp is a jump.
fn jump_from_the_ramp(
    last: &StepReport,
    output: &[f64],
    ramped: bool,
    before_jump: &mut [f64],
    jump: &mut [f64],
) {
    for (i, (before, jump)) in before_jump.iter_mut().zip(jump.iter_mut()).enumerate() {
        let rate = if ramped { last.rate_start[i] } else { 0.0 };
        *before = last.output_start[i] + last.h * rate;
        *jump = output[i] - *before;
    }
}

/// Solves `L L^T x = b` in place, `L` the lower triangle of `factor` (as
/// [`is_symmetric_positive_definite`] leaves it).
fn cholesky_solve(factor: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        for k in 0..i {
            b[i] -= factor[i * n + k] * b[k];
        }
        b[i] /= factor[i * n + i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            b[i] -= factor[k * n + i] * b[k];
        }
        b[i] /= factor[i * n + i];
    }
}

/// Symmetric (to a relative 1e-9) and positive definite (Cholesky succeeds).
/// `scratch` holds `n * n` numbers; nothing is allocated.
pub fn is_symmetric_positive_definite(m: &[f64], n: usize, scratch: &mut [f64]) -> bool {
    let scale = m.iter().fold(0.0f64, |acc, x| acc.max(x.abs()));
    if !scale.is_finite() || scale == 0.0 {
        return false;
    }
    for i in 0..n {
        for j in 0..i {
            if (m[i * n + j] - m[j * n + i]).abs() > 1e-9 * scale {
                return false;
            }
        }
    }
    let l = &mut scratch[..n * n];
    for j in 0..n {
        let mut diagonal = m[j * n + j];
        for k in 0..j {
            diagonal -= l[j * n + k] * l[j * n + k];
        }
        if diagonal.is_nan() || diagonal <= 0.0 {
            return false;
        }
        let pivot = diagonal.sqrt();
        l[j * n + j] = pivot;
        for i in j + 1..n {
            let mut entry = m[i * n + j];
            for k in 0..j {
                entry -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = entry / pivot;
        }
    }
    true
}
