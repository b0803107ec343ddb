//! What the master hands the law, inferred from the signals while the loop
//! runs (docs/law.md section 11): whether the `qddot` input is the arm's
//! acceleration at all, and if it is, under which torque it was taken and
//! which torque the arm holds over a step.
//!
//! `q'` is the arm's state, the same whatever order a master steps its FMUs
//! in, while `q''` has direct feedthrough from the torque. At the point
//! `t_(k+1)`, after a step `h` over which the torque `y_k` was held, the
//! trapezoid rule leaves the residual
//!
//! ```text
//! r = (q'_(k+1) - q'_k) / h - (a_k + a_(k+1)) / 2
//!   ~ +M^-1 d_k / 2        a handed under the torque of the step that ended (Jacobi)
//!   ~ -M^-1 d_(k+1) / 2    a handed under the torque acting from now on (Gauss-Seidel)
//!   ~ 0                    a torque ramped without jumps (first-order hold)
//! ```
//!
//! and, where a Gauss-Seidel master steps the controller first and the arm
//! then under the torque just computed, `r ~ +M^-1 d_(k+1) / 2`: `q''` is
//! then the one of the torque acting over the step that ended, as in the
//! first case, but that torque is the law's newest.
//!
//! Here `d_k = y_k - y_(k-1)` is the torque's change at `t_k`, far above the
//! rule's own `O(h^2)` error. Where a master ramps the torque, `d_k` is its
//! jump from where the arm's last ramp got to (`y_k - y_(k-1) - h y'_(k-1)`,
//! [`TorqueChange`]): none under Gauss-Seidel, the torque's second difference
//! where the arm continues the ramp handed out at a point (the Jacobi
//! master, dependency order), small enough that a case is taken on it only
//! at a higher score. `M^-1` is positive definite, so the normalized
//! correlations of `r` with `d_k` and with `d_(k+1)` tell the cases apart:
//! the first is the larger in the first case, the second in the last, and
//! the second is negative in the second case. Only the first case needs the
//! law's correction; in the others the acceleration handed is the one the
//! law needs as it is. The arm holds the torque handed out at the step's
//! start in the first two cases and the one of the step being taken in the
//! last ([`TorqueHeld`]). In the third both are about 0: where `r`'s part
//! along each change is below a quarter of `lambda_min(M^-1) |d|^2` (half
//! the least a jump could give), the torque is taken as ramped and `q''` as
//! it is. While the torque changes smoothly `d_k ~ d_(k+1)` and the two
//! correlations agree: the
//! evidence that tells the first case from the last comes where the changes
//! differ (the first steps, a transient), and the verdict holds between. The
//! sums are smoothed over [`MEMORY`] steps, and the verdict changes with
//! hysteresis.
//!
//! The first step the torque changes after is decided on its own, since a
//! wrong timing for the few steps the correlations need can already lose an
//! arm whose law predicts and holds its torque: there `d_k = 0`, so in the
//! first case `r` is the rule's error alone, while in the others its part
//! along `d_(k+1)` is at least `lambda_min(M^-1) |d_(k+1)|^2 / 2`. Half of
//! that, with the declared `lambda_min_invM`, is the threshold. With a
//! nominal model the jump's residual is also predicted, `+-Mh^-1 d_(k+1) / 2`:
//! one that misses it by more than its own size is a first point whose `q''`
//! was taken under another torque than the one handed out there (a loop that
//! read the arm before it set its torque, under the arm's start value), and
//! that step is not weighed (a `q''` of zeros there is an input left at its
//! start value, which the points it stays unchanged at judge). A first point
//! whose `q'` and `q''` are all zero is a master that had not connected its
//! inputs yet: neither the step from it nor the next is weighed.
//!
//! An input that stays bit for bit the same at consecutive points while `q'`
//! moves is not connected (or was disconnected: a master then holds its last
//! value). The law then goes on from `q'` alone.

use crate::last_point::LastPoint;
use crate::parameters::{
    AccelerationSource, AccelerationTiming, Discretization, InertiaEstimate, TorqueOutput,
};
use serde::{Deserialize, Serialize};

/// Steps: the time constant of the smoothed sums, in steps of the loop.
pub const MEMORY: f64 = 8.0;
/// The score (the correlation of `r` with the change a case points to) above
/// which that case is taken, if it leads the others' by the margin.
const DECISIVE: f64 = 0.5;
const MARGIN: f64 = 0.05;
/// The same score where a master ramps the torque: the jumps there are the
/// torque's departures from the ramp, second differences about as small as
/// the rule's own error and noise, so the evidence must be clearer.
const DECISIVE_RAMPED: f64 = 0.7;
/// The smoothed sums kept for each joint.
const SUMS: usize = 5;
/// Points at which the input did not change while `q'` did, after which it
/// is taken as not connected.
const UNCHANGED_POINTS: u32 = 2;
/// A jump `d` of the torque moves `r` along it by at least
/// `lambda_min(M^-1) |d|^2 / 2`; below this fraction of `lambda_min |d|^2`
/// (half that) no jump is seen.
const JUMP_FRACTION: f64 = 0.25;

/// `r`'s part along a change (`cross = r . d`, `changes = |d|^2`) is less
/// than any jump of that change could give, with `response_floor` the
/// declared lower bound of the eigenvalues of `M^-1`.
fn below_a_jump(cross: f64, changes: f64, response_floor: f64) -> bool {
    cross.abs() < JUMP_FRACTION * response_floor * changes
}

/// Which torque the arm holds over a step, as the residual shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TorqueHeld {
    /// The one handed out at the step's start: a Jacobi master, OMSimulator's
    /// dependency order, a loop that sets the torque before it reads `q''`.
    HandedOut,
    /// The one of the step being taken: a Gauss-Seidel master that steps the
    /// controller first and the arm after it under the torque just computed.
    OfTheStep,
    /// Ramped, without jumps (a first-order hold).
    Ramped,
    /// Ramped on from the torque handed out at the rate of the step before
    /// (a first-order hold under a master that sets every input before any
    /// FMU steps: dependency order), as only the step means tell it.
    Extrapolated,
}

/// What the master hands, as the law last inferred it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Coupling {
    /// The `qddot` input carries the arm's acceleration.
    pub measured: bool,
    /// Under which torque it was taken (meaningful while `measured`).
    pub timing: AccelerationTiming,
    /// Which torque the arm holds over a step (seen only while `measured`;
    /// kept from the last evidence otherwise).
    pub held: TorqueHeld,
}

impl Coupling {
    /// Before any evidence: the input taken as measured, under the torque of
    /// the step that ended. Until the torque first changes the two timings
    /// ask the same of the law, and the first change decides.
    pub const START: Coupling = Coupling {
        measured: true,
        timing: AccelerationTiming::PreviousTorque,
        held: TorqueHeld::HandedOut,
    };

    /// The acceleration source and timing the law uses with this inference,
    /// for the declared ones (an inferred choice takes the inferred value).
    pub fn resolve(
        self,
        source: AccelerationSource,
        timing: AccelerationTiming,
    ) -> (AccelerationSource, AccelerationTiming) {
        let source = match source {
            AccelerationSource::Inferred if self.measured => AccelerationSource::Input,
            AccelerationSource::Inferred => AccelerationSource::StepMeans,
            declared => declared,
        };
        let timing = match timing {
            AccelerationTiming::Inferred => self.timing,
            declared => declared,
        };
        (source, timing)
    }

    /// The torque output in force with this inference, for the declared one
    /// and the inertia estimate: a mean over a step only where a nominal
    /// model predicts the ramp well and the acceleration handed shows which
    /// torque the arm holds. Where a master ramps the torque (`ramped`), the
    /// torque reached, but for the Jacobi order: that master could only
    /// continue the last ramp a step late, so it is handed the mean to hold,
    /// with no rate ([`TorqueOutput::hands_out_a_rate`]).
    pub fn torque_output(
        self,
        declared: TorqueOutput,
        inertia: InertiaEstimate,
        ramped: bool,
    ) -> TorqueOutput {
        if declared != TorqueOutput::Inferred {
            return declared;
        }
        let jacobi = self.timing == AccelerationTiming::PreviousTorque;
        match (inertia, self.measured, self.held) {
            (InertiaEstimate::Model, true, TorqueHeld::HandedOut) if !ramped || jacobi => {
                TorqueOutput::HeldMean
            }
            (InertiaEstimate::Model, true, TorqueHeld::OfTheStep) if !ramped => {
                TorqueOutput::StepMean
            }
            _ => TorqueOutput::Reached,
        }
    }

    /// The discretization in force with this inference, for the declared one
    /// and the inertia estimate: the predictive rule only where a nominal
    /// model keeps it stable.
    pub fn discretization(
        self,
        declared: Discretization,
        inertia: InertiaEstimate,
    ) -> Discretization {
        match (declared, inertia) {
            (Discretization::Inferred, InertiaEstimate::Model) => Discretization::Predictive,
            (Discretization::Inferred, _) => Discretization::Implicit,
            (declared, _) => declared,
        }
    }
}

/// How a step took `q''`, as the law used it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelerationTaken {
    /// Estimated from `q'`: the input is not connected, or the law was told
    /// to estimate it.
    Estimated,
    /// The input, taken under the torque of the step that ended, corrected
    /// to the torque acting now.
    UnderPreviousTorque,
    /// The input, taken under the torque acting now, used as it is.
    UnderCurrentTorque,
    /// Estimated from `q'` and corrected to the torque acting now with the
    /// arm's response identified from `q'`: the step means show the arm
    /// holding the torque handed out over each step.
    EstimatedAndCorrected,
    /// Estimated from `q'`, what the torque each step computes moves the
    /// step means by taken out of the estimate with the arm's response
    /// identified from `q'`: the means show the arm holding that torque over
    /// the step, or ramping it.
    EstimatedWithItsJumps,
}

impl AccelerationTaken {
    pub fn of(source: AccelerationSource, timing: AccelerationTiming) -> Self {
        match (source, timing) {
            (AccelerationSource::Input, AccelerationTiming::PreviousTorque) => {
                AccelerationTaken::UnderPreviousTorque
            }
            (AccelerationSource::Input, _) => AccelerationTaken::UnderCurrentTorque,
            _ => AccelerationTaken::Estimated,
        }
    }

    /// The code of the FMU's `acceleration_in_force` output.
    pub fn code(self) -> u8 {
        match self {
            AccelerationTaken::Estimated => 0,
            AccelerationTaken::UnderPreviousTorque => 1,
            AccelerationTaken::UnderCurrentTorque => 2,
            AccelerationTaken::EstimatedAndCorrected => 3,
            AccelerationTaken::EstimatedWithItsJumps => 4,
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            AccelerationTaken::Estimated => {
                "qddot is not the arm's acceleration (not connected): the law estimates it from qdot"
            }
            AccelerationTaken::UnderPreviousTorque => {
                "qddot is taken under the torque of the step that ended (Jacobi order): the law corrects it to the torque acting now"
            }
            AccelerationTaken::UnderCurrentTorque => {
                "qddot is taken under the torque acting now (Gauss-Seidel or dependency order): the law uses it as it is"
            }
            AccelerationTaken::EstimatedAndCorrected => {
                "qddot is not the arm's acceleration (not connected): the law estimates it from qdot, and as the arm holds the torque handed out over each step, corrects the estimate to the torque acting now with the arm's response identified from qdot"
            }
            AccelerationTaken::EstimatedWithItsJumps => {
                "qddot is not the arm's acceleration (not connected): the law estimates it from qdot, and as the arm holds over each step the torque computed in it (Gauss-Seidel order), or as a first-order hold ramps the torque, takes what the torque each step computes moves the step means by out of the estimate with the arm's response identified from qdot"
            }
        }
    }
}

/// What a step did with what the master hands: how it took `q''`, and which
/// torque it handed out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CouplingInForce {
    pub acceleration: AccelerationTaken,
    pub torque_output: TorqueOutput,
}

/// How a case predicts the residual from a jump: `r = sign Mh^-1 d / 2`,
/// with `d` the torque's change at the last point (`at = 0`) or here
/// (`at = 1`). `q''` taken under the torque of the step that ended sees the
/// last point's jump (`+`); taken under the torque acting from here on, the
/// jump here, which the arm made before (`-`, dependency order) or, holding
/// the torque of the step being taken, over the step that ended (`+`, a
/// Gauss-Seidel master that steps the controller first). `None` where no
/// jump shows (a ramped torque).
pub fn jump_case(timing: AccelerationTiming, held: TorqueHeld) -> Option<(usize, f64)> {
    match (timing, held) {
        (AccelerationTiming::PreviousTorque, _) => Some((0, 1.0)),
        (AccelerationTiming::Current, TorqueHeld::HandedOut) => Some((1, -1.0)),
        (AccelerationTiming::Current, TorqueHeld::OfTheStep) => Some((1, 1.0)),
        _ => None,
    }
}

/// The torque's change at a point, as the arm met it: the jump from the
/// torque it held to the one handed out, or where a master ramps the torque
/// (`ramped`), from the one its ramp reached; with a nominal model
/// (`nominal_jumps`), `Mh^-1` times the last point's change and this one.
#[derive(Debug, Clone, Copy)]
pub struct TorqueChange<'a> {
    pub torque: &'a [f64],
    pub nominal_jumps: Option<[&'a [f64]; 2]>,
    pub ramped: bool,
}

/// The evidence: the last point's signals and the smoothed sums.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingInference {
    last: LastPoint,
    /// Smoothed `r . d_k`, `r . d_(k+1)`, `|r|^2`, `|d_k|^2`, `|d_(k+1)|^2`.
    sums: [f64; SUMS],
    /// Consecutive points at which the input did not change while `q'` did.
    unchanged: u32,
    /// Steps still to pass unweighed after a start point of zeros.
    unconnected_steps: u8,
    verdict: Coupling,
}

impl CouplingInference {
    pub fn new(n: usize) -> Self {
        CouplingInference {
            last: LastPoint::new(n),
            sums: [0.0; SUMS],
            unchanged: 0,
            unconnected_steps: 0,
            verdict: Coupling::START,
        }
    }

    pub fn verdict(&self) -> Coupling {
        self.verdict
    }

    /// Some evidence has been weighed: the torque has changed, or the input
    /// was found not connected.
    pub fn decided(&self) -> bool {
        self.sums[3] > 0.0 || self.sums[4] > 0.0 || !self.verdict.measured
    }

    /// Every vector has `n` entries (checked on a restored state).
    pub fn fits(&self, n: usize) -> bool {
        self.last.fits(n)
    }

    /// The normalized correlations of the residual with `d_k` and with
    /// `d_(k+1)`, and whether both changes have been seen.
    pub fn correlations(&self) -> (f64, f64, bool) {
        let [cross_before, cross_now, residual, changes_before, changes_now] = self.sums;
        if !(changes_before > 0.0 && changes_now > 0.0 && residual > 0.0) {
            return (0.0, 0.0, false);
        }
        (
            cross_before / (residual * changes_before).sqrt(),
            cross_now / (residual * changes_now).sqrt(),
            true,
        )
    }

    /// Becomes a copy of `other` without allocating.
    pub fn copy_from(&mut self, other: &CouplingInference) {
        self.last.copy_from(&other.last);
        self.sums = other.sums;
        self.unchanged = other.unchanged;
        self.unconnected_steps = other.unconnected_steps;
        self.verdict = other.verdict;
    }

    /// The torque's change at the last point.
    pub fn last_change(&self) -> &[f64] {
        &self.last.change
    }

    /// At a new point, with `q'`, the `qddot` input and the torque's
    /// `change` here: weighs the step that ended here, then records this
    /// point and `h`, the step to be taken from it. `response_floor` is the
    /// declared lower bound of the eigenvalues of `M^-1`.
    pub fn observe(
        &mut self,
        qdot: &[f64],
        qddot: &[f64],
        change: &TorqueChange,
        h: f64,
        response_floor: f64,
    ) {
        if self.last.recorded {
            self.weigh(qdot, qddot, change, response_floor);
        }
        self.last.record(qdot, qddot, change.torque, h);
    }

    /// The timing and the torque held that the evidence points to: the case
    /// whose correlation is decisive and leads the others' by the margin;
    /// the ones in force while none does, or before both changes have been
    /// seen.
    fn order(&self, response_floor: f64, decisive: f64) -> (AccelerationTiming, TorqueHeld) {
        let (previous, current, seen) = self.correlations();
        let in_force = (self.verdict.timing, self.verdict.held);
        if !seen {
            return in_force;
        }
        // No jump along either change: the master ramps the torque, and
        // there is nothing to correct.
        let [cross_before, cross_now, _, changes_before, changes_now] = self.sums;
        if below_a_jump(cross_before, changes_before, response_floor)
            && below_a_jump(cross_now, changes_now, response_floor)
        {
            return (AccelerationTiming::Current, TorqueHeld::Ramped);
        }
        // The first case's score, then the second's and the last's.
        let scores = [previous, -current, current];
        let (best, runner_up) = if previous >= current.abs() {
            (0, current.abs())
        } else {
            (
                if current < 0.0 { 1 } else { 2 },
                previous.max(-current.abs()),
            )
        };
        if scores[best] < decisive || scores[best] < runner_up + MARGIN {
            return in_force;
        }
        match best {
            0 => (AccelerationTiming::PreviousTorque, TorqueHeld::HandedOut),
            1 => (AccelerationTiming::Current, TorqueHeld::HandedOut),
            _ => (AccelerationTiming::Current, TorqueHeld::OfTheStep),
        }
    }

    /// The case a step names against the verdict, with a nominal model's
    /// `Mh^-1 d_k` and `Mh^-1 d_(k+1)` (`nominal_jumps`): each case predicts
    /// `r` as half a jump (a Jacobi master `+Mh^-1 d_k / 2`, dependency order
    /// `-Mh^-1 d_(k+1) / 2`, a Gauss-Seidel master that steps the controller
    /// first `+Mh^-1 d_(k+1) / 2`). The step names the case it misses least
    /// if it misses the verdict's by more than that prediction's size and
    /// this one by less than half its own. A torque that alternates from
    /// step to step, as a wrong correction soon makes it, leaves the
    /// correlations no way to part the cases; the nominal jumps still do.
    /// A ramp's verdict is left to the correlations.
    fn overturned(
        &self,
        qdot: &[f64],
        qddot: &[f64],
        [before, now]: [&[f64]; 2],
    ) -> Option<(AccelerationTiming, TorqueHeld)> {
        let cases = [
            (AccelerationTiming::PreviousTorque, TorqueHeld::HandedOut),
            (AccelerationTiming::Current, TorqueHeld::HandedOut),
            (AccelerationTiming::Current, TorqueHeld::OfTheStep),
        ];
        let verdict = (self.verdict.timing, self.verdict.held);
        let in_force = cases.iter().position(|case| *case == verdict)?;
        let misses = cases.map(|(timing, held)| {
            let (at, sign) = jump_case(timing, held).expect("each case has a jump");
            self.jump_miss(qdot, qddot, [before, now][at], sign)
        });
        let best = (0..cases.len()).min_by(|&a, &b| misses[a].0.total_cmp(&misses[b].0))?;
        let ((best_miss, best_size), (miss, size)) = (misses[best], misses[in_force]);
        (best != in_force && miss > size && best_miss < 0.25 * best_size).then_some(cases[best])
    }

    /// Whether a point has been recorded (the residual needs one).
    pub fn recorded(&self) -> bool {
        self.last.recorded
    }

    /// `2 r` of joint `i`: for a master that hands `q''` under the torque of
    /// the step that ended, the jump the arm's `q''` made at the last point
    /// (the trapezoid rule gives `q''` just after it); for one that hands it
    /// under the torque acting from here on, minus the jump here.
    pub fn arm_jump(&self, qdot: &[f64], qddot: &[f64], i: usize) -> f64 {
        2.0 * self.residual(qdot, qddot, i)
    }

    /// Joint `i`'s `r` over the step that ended here.
    fn residual(&self, qdot: &[f64], qddot: &[f64], i: usize) -> f64 {
        let last = &self.last;
        (qdot[i] - last.qdot[i]) / last.step - 0.5 * (last.qddot[i] + qddot[i])
    }

    /// How far the residual is from `sign Mh^-1 d / 2` (`nominal_jump` is
    /// `Mh^-1 d`), and that prediction's size, both squared.
    fn jump_miss(
        &self,
        qdot: &[f64],
        qddot: &[f64],
        nominal_jump: &[f64],
        sign: f64,
    ) -> (f64, f64) {
        let (mut miss, mut size) = (0.0, 0.0);
        for (i, jump) in nominal_jump.iter().enumerate() {
            let predicted = 0.5 * sign * jump;
            miss += (self.residual(qdot, qddot, i) - predicted).powi(2);
            size += predicted * predicted;
        }
        (miss, size)
    }

    /// The step's terms of the sums, pooled over the joints, and whether the
    /// input stayed bit for bit the same and whether `q'` moved.
    fn step_terms(&self, qdot: &[f64], qddot: &[f64], change: &[f64]) -> ([f64; SUMS], bool, bool) {
        let last = &self.last;
        let mut step = [0.0; SUMS];
        let (mut same, mut moved) = (true, false);
        for i in 0..qdot.len() {
            let r = self.residual(qdot, qddot, i);
            let (before, now) = (last.change[i], change[i]);
            for (sum, x) in
                step.iter_mut()
                    .zip([r * before, r * now, r * r, before * before, now * now])
            {
                *sum += x;
            }
            same &= qddot[i].to_bits() == last.qddot[i].to_bits();
            moved |= qdot[i] != last.qdot[i];
        }
        (step, same, moved)
    }

    fn weigh(&mut self, qdot: &[f64], qddot: &[f64], change: &TorqueChange, response_floor: f64) {
        let nominal_jumps = change.nominal_jumps;
        let (step, same, moved) = self.step_terms(qdot, qddot, change.torque);
        // A start point of zeros is a master that had not connected its
        // inputs yet (fmpy's SSP runner starts every connection at 0, the
        // arm's torque too): neither that step nor the next, over which the
        // arm held a torque the law did not hand out, says anything of the
        // order.
        if self
            .last
            .qdot
            .iter()
            .chain(&self.last.qddot)
            .all(|&x| x == 0.0)
        {
            self.unconnected_steps = 2;
        }
        if self.unconnected_steps > 0 {
            self.unconnected_steps -= 1;
            return;
        }
        let first_change = self.sums[3] == 0.0 && step[3] == 0.0 && step[4] > 0.0;
        let misread_start = first_change
            && !below_a_jump(step[1], step[4], response_floor)
            && self.last.qddot.iter().any(|&x| x != 0.0)
            && nominal_jumps.is_some_and(|[_, now]| {
                let (miss, size) = self.jump_miss(qdot, qddot, now, step[1].signum());
                miss > size
            });
        if !misread_start {
            let forget = (-1.0 / MEMORY).exp();
            for (sum, x) in self.sums.iter_mut().zip(step) {
                *sum = forget * *sum + (1.0 - forget) * x;
            }
            if !self.sums.iter().all(|sum| sum.is_finite()) {
                // Evidence from inputs too large to weigh is no evidence.
                self.sums = [0.0; SUMS];
                return;
            }
        }
        self.unchanged = match (same, moved) {
            (true, true) => self.unchanged.saturating_add(1),
            (true, false) => self.unchanged,
            (false, _) => 0,
        };
        let measured = self.unchanged < UNCHANGED_POINTS;
        let overturned = match (misread_start || first_change, measured, nominal_jumps) {
            (false, true, Some(jumps)) => self.overturned(qdot, qddot, jumps),
            _ => None,
        };
        let (timing, seen_held) = if misread_start {
            (self.verdict.timing, self.verdict.held)
        } else if let Some(turned) = overturned {
            // The old order's evidence would outvote the new one for several
            // steps, while a wrong correction can lose the arm in as many: the
            // evidence starts over from this step.
            self.sums = step;
            turned
        } else if first_change {
            // step[1] is r . d_(k+1), step[4] |d_(k+1)|^2; its sign tells the
            // last two cases apart.
            if below_a_jump(step[1], step[4], response_floor) {
                (AccelerationTiming::PreviousTorque, TorqueHeld::HandedOut)
            } else if step[1] < 0.0 {
                (AccelerationTiming::Current, TorqueHeld::HandedOut)
            } else {
                (AccelerationTiming::Current, TorqueHeld::OfTheStep)
            }
        } else {
            let decisive = if change.ramped {
                DECISIVE_RAMPED
            } else {
                DECISIVE
            };
            self.order(response_floor, decisive)
        };
        // An input not connected says nothing of the torque held.
        let held = if measured {
            seen_held
        } else {
            self.verdict.held
        };
        self.verdict = Coupling {
            measured,
            timing,
            held,
        };
    }
}
