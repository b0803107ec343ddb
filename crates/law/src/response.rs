//! The arm's response to a change of torque, `M^-1`, identified while the
//! loop runs: what the correction of an acceleration measured under the
//! previous step's torque ([`crate::AccelerationTiming::PreviousTorque`])
//! multiplies the torque's change by when the law has only the scalar `mu I`.
//!
//! At the communication point `t_k` the torque jumps by `dv_k` and `q''` by
//! `J_k = M^-1 dv_k`. The master hands `q''` just before each point (`a_k`)
//! and `q'` at each point, so one step later the trapezoid rule over the step
//! gives `q''(t_k+) = 2 (q'_(k+1) - q'_k) / h_k - a_(k+1)` to `O(h^2)`, and with
//! it the jump `J_k`. Recursive least squares with exponential forgetting
//! (time constant [`TIME_CONSTANT`]) fits `B ~ M^-1` to the pairs
//! `(dv_k, J_k)`; it starts from `I / mu`. An estimate `B dv` that no
//! inverse inertia within the declared eigenvalue bounds (halved and
//! doubled) could give is not used: the law falls back to `dv / mu`.
//!
//! From `q'` alone ([`TorqueResponse::observe_means`]) the jumps show in the
//! step means `m_j`, the mean of `q''` over the step from `t_j`:
//! `m_j - m_(j-1) = J_j + h q'''` to `O(h^2)`, and `h q'''` cancels in the
//! next difference, `m_j - 2 m_(j-1) + m_(j-2) = B (dv_j - dv_(j-1))` to
//! `O(h^2 q'''')`, which the same fit takes. A second fit takes the same
//! differences against the torque's changes a point later, as an arm shows
//! them that holds over each step the torque computed in it (a Gauss-Seidel
//! master that steps the controller first), a third against the mean of the
//! two, as an arm shows them that ramps the torque over the step (a
//! first-order hold under a Gauss-Seidel master), a fourth against one and
//! a half times the change less half the one before, as an arm shows them
//! that ramps on at the last step's rate from the torque handed out (a
//! first-order hold under a master that sets every input before any FMU
//! steps): whichever predicts them clearly better than the others says
//! which torque the arm holds ([`TorqueResponse::means_timing`]).

use crate::coupling::TorqueHeld;
use crate::last_point::LastPoint;
use serde::{Deserialize, Serialize};

/// s: how long the fit remembers, so that it follows `M^-1(q)` as the arm moves.
pub const TIME_CONSTANT: f64 = 0.2;
/// The fit's starting covariance, per unit of torque change squared: large,
/// so that the first jumps outweigh the starting `I / mu`.
const INITIAL_COVARIANCE: f64 = 100.0;
/// The smoothing gain of the fits' errors from `q'` alone: about ten
/// points.
const TIMING_GAIN: f64 = 0.1;
/// The points the fits from `q'` alone learn from before their errors say
/// which torque the arm held.
const TIMING_POINTS: u32 = 5;
/// How much better one fit must predict than the others to say so.
const TIMING_RATIO: f64 = 0.25;
/// The share of the differences' squared size a fit may leave unexplained
/// and still say so.
const UNEXPLAINED: f64 = 0.25;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TorqueResponse {
    /// `B` and the fit's covariance `P`, row-major `n x n`.
    b: Vec<f64>,
    p: Vec<f64>,
    last: LastPoint,
    means: MeanPoints,
}

/// What the fit from `q'` alone keeps of the last points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct MeanPoints {
    /// `q'` at the last point.
    qdot: Vec<f64>,
    /// The mean of `q''` over the step that ended there, and its change
    /// from the mean over the step before.
    mean: Vec<f64>,
    mean_change: Vec<f64>,
    /// The torque's change at the last point, and at the one before, and
    /// the change of that change over the point before.
    change: Vec<f64>,
    change_before: Vec<f64>,
    change_change_before: Vec<f64>,
    /// The time of the last point, and the step taken from it.
    at: f64,
    step: f64,
    /// Points recorded, counted up to 3.
    seen: u8,
    /// The fits of the same differences, `B` and its covariance, to the
    /// torque's changes a point later, as an arm that holds over each step
    /// the torque computed in it shows them (a Gauss-Seidel master that
    /// steps the controller first), and to the mean of the two, as an arm
    /// that ramps the torque over the step shows them (a first-order hold),
    /// and to one and a half of them less half the one before, as an arm
    /// shows them that ramps on at the rate of the step before.
    others: [(Vec<f64>, Vec<f64>); 3],
    /// The squared errors the four fits predicted the differences with,
    /// before they learnt from them (handed out, of the step, ramped,
    /// extrapolated), and
    /// the differences' own squared size, smoothed; and how many points the
    /// fits have learnt from.
    misses: [f64; 5],
    learnt: u32,
    /// The torque the arm was last found to hold, and the points learnt
    /// from when it was.
    timing: Option<TorqueHeld>,
    found_at: u32,
}

impl MeanPoints {
    fn new(n: usize, mu: f64) -> Self {
        MeanPoints {
            qdot: vec![0.0; n],
            mean: vec![0.0; n],
            mean_change: vec![0.0; n],
            change: vec![0.0; n],
            change_before: vec![0.0; n],
            change_change_before: vec![0.0; n],
            at: 0.0,
            step: 0.0,
            seen: 0,
            others: [
                starting_fit(n, mu),
                starting_fit(n, mu),
                starting_fit(n, mu),
            ],
            misses: [0.0; 5],
            learnt: 0,
            timing: None,
            found_at: 0,
        }
    }

    fn fits(&self, n: usize) -> bool {
        [
            &self.qdot,
            &self.mean,
            &self.mean_change,
            &self.change,
            &self.change_before,
            &self.change_change_before,
        ]
        .iter()
        .all(|v| v.len() == n)
            && self
                .others
                .iter()
                .all(|(b, p)| b.len() == n * n && p.len() == n * n)
    }

    fn copy_from(&mut self, other: &MeanPoints) {
        self.qdot.copy_from_slice(&other.qdot);
        self.mean.copy_from_slice(&other.mean);
        self.mean_change.copy_from_slice(&other.mean_change);
        self.change.copy_from_slice(&other.change);
        self.change_before.copy_from_slice(&other.change_before);
        self.change_change_before
            .copy_from_slice(&other.change_change_before);
        self.at = other.at;
        self.step = other.step;
        self.seen = other.seen;
        for ((b, p), (other_b, other_p)) in self.others.iter_mut().zip(&other.others) {
            b.copy_from_slice(other_b);
            p.copy_from_slice(other_p);
        }
        self.misses = other.misses;
        self.learnt = other.learnt;
        self.timing = other.timing;
        self.found_at = other.found_at;
    }

    /// The torque held, once the fits have learnt from [`TIMING_POINTS`]
    /// points: the one whose fit explains all but [`UNEXPLAINED`] of the
    /// differences and predicts them [`TIMING_RATIO`] times better than the
    /// others; kept until another fit that explains them predicts them as
    /// much better than its. Where the torque is smooth, the differences are
    /// down at the rule's `O(h^2 q^(4))` and no fit explains them: nothing is
    /// found or overturned there. The ramp on at the last step's rate is
    /// weighed only where a master reads that rate (`torque_ramped`).
    fn timing_found(&self, torque_ramped: bool) -> Option<TorqueHeld> {
        const HELD: [TorqueHeld; 4] = [
            TorqueHeld::HandedOut,
            TorqueHeld::OfTheStep,
            TorqueHeld::Ramped,
            TorqueHeld::Extrapolated,
        ];
        if self.learnt < TIMING_POINTS {
            return None;
        }
        let [misses @ .., size] = self.misses;
        let explains = |i: usize| misses[i] < UNEXPLAINED * size;
        let better = |i: usize, j: usize| explains(i) && misses[i] < TIMING_RATIO * misses[j];
        let cases = if torque_ramped { 4 } else { 3 };
        if let Some(best) = (0..cases).find(|&i| (0..cases).all(|j| j == i || better(i, j))) {
            return Some(HELD[best]);
        }
        let found = self.timing?;
        let at = HELD.iter().position(|&held| held == found)?;
        (!(0..cases).any(|j| better(j, at))).then_some(found)
    }
}

/// `B = I / mu` and its starting covariance.
fn starting_fit(n: usize, mu: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut b, mut p) = (vec![0.0; n * n], vec![0.0; n * n]);
    for i in 0..n {
        b[i * n + i] = 1.0 / mu;
        p[i * n + i] = INITIAL_COVARIANCE;
    }
    (b, p)
}

impl TorqueResponse {
    /// The fit for `n` joints, starting from `I / mu`.
    pub fn new(n: usize, mu: f64) -> Self {
        let (b, p) = starting_fit(n, mu);
        TorqueResponse {
            b,
            p,
            last: LastPoint::new(n),
            means: MeanPoints::new(n, mu),
        }
    }

    pub fn dof(&self) -> usize {
        self.last.qdot.len()
    }

    /// Every vector has the length `n` asks for (checked on a restored state).
    pub fn fits(&self, n: usize) -> bool {
        self.b.len() == n * n && self.p.len() == n * n && self.last.fits(n) && self.means.fits(n)
    }

    /// Becomes a copy of `other` without allocating.
    pub fn copy_from(&mut self, other: &TorqueResponse) {
        self.b.copy_from_slice(&other.b);
        self.p.copy_from_slice(&other.p);
        self.last.copy_from(&other.last);
        self.means.copy_from(&other.means);
    }

    /// At a new communication point, with `q'` and the `q''` handed there:
    /// learns from the jump at the last point, then records this point and
    /// the torque's `change` here, and `h`, the step to be taken from it.
    /// `scratch` holds `2 n` numbers.
    pub fn observe(
        &mut self,
        qdot: &[f64],
        qddot: &[f64],
        change: &[f64],
        h: f64,
        scratch: &mut [f64],
    ) {
        if self.last.recorded {
            self.learn(qdot, qddot, scratch);
        }
        self.last.record(qdot, qddot, change, h);
    }

    fn learn(&mut self, qdot: &[f64], qddot: &[f64], scratch: &mut [f64]) {
        let n = self.dof();
        let (jump, px) = scratch[..2 * n].split_at_mut(n);
        let last = &self.last;
        for (i, j) in jump.iter_mut().enumerate() {
            let mean = (qdot[i] - last.qdot[i]) / last.step;
            *j = 2.0 * mean - qddot[i] - last.qddot[i];
        }
        let (step, x) = (last.step, &last.change);
        fit(&mut self.b, &mut self.p, x, jump, step, px);
    }

    /// At the communication point `t`, with `q'` only: learns from the step
    /// means' second difference, then records this point, the torque's
    /// `change` here and `h`. Where the last point recorded is not the one
    /// a step before (the means were not taken meanwhile), they start over,
    /// and so does the timing. `scratch` holds `6 n` numbers.
    pub fn observe_means(
        &mut self,
        t: f64,
        qdot: &[f64],
        change: &[f64],
        h: f64,
        torque_ramped: bool,
        scratch: &mut [f64],
    ) {
        let n = self.dof();
        let (x, rest) = scratch[..6 * n].split_at_mut(n);
        let (x_late, rest) = rest.split_at_mut(n);
        let (x_ramped, rest) = rest.split_at_mut(n);
        let (x_extrapolated, rest) = rest.split_at_mut(n);
        let (observed, px) = rest.split_at_mut(n);
        let points = &mut self.means;
        if points.seen > 0 && (t - points.at - points.step).abs() > 0.5 * points.step {
            points.seen = 0;
            points.misses = [0.0; 5];
            points.learnt = 0;
            points.timing = None;
            points.found_at = 0;
        }
        if points.seen > 0 {
            for i in 0..n {
                let mean = (qdot[i] - points.qdot[i]) / points.step;
                let mean_change = mean - points.mean[i];
                observed[i] = mean_change - points.mean_change[i];
                x[i] = points.change[i] - points.change_before[i];
                x_late[i] = change[i] - points.change[i];
                x_ramped[i] = 0.5 * (x[i] + x_late[i]);
                x_extrapolated[i] = 1.5 * x[i] - 0.5 * points.change_change_before[i];
                points.change_change_before[i] = x[i];
                points.mean[i] = mean;
                points.mean_change[i] = mean_change;
            }
        }
        let learns = points.seen == 3;
        points.seen = (points.seen + 1).min(3);
        points.qdot.copy_from_slice(qdot);
        points.at = t;
        std::mem::swap(&mut points.change_before, &mut points.change);
        points.change.copy_from_slice(change);
        let step = std::mem::replace(&mut points.step, h);
        if learns {
            let [(b_late, p_late), (b_ramped, p_ramped), (b_on, p_on)] = &mut points.others;
            let missed = [
                fit(&mut self.b, &mut self.p, x, observed, step, px),
                fit(b_late, p_late, x_late, observed, step, px),
                fit(b_ramped, p_ramped, x_ramped, observed, step, px),
                fit(b_on, p_on, x_extrapolated, observed, step, px),
            ];
            if let [Some(handed_out), Some(of_the_step), Some(interpolated), Some(extrapolated)] =
                missed
            {
                let size = observed.iter().map(|o| o * o).sum();
                let now = [handed_out, of_the_step, interpolated, extrapolated, size];
                for (smoothed, now) in points.misses.iter_mut().zip(now) {
                    *smoothed += TIMING_GAIN * (now - *smoothed);
                }
                points.learnt = points.learnt.saturating_add(1);
                let found = points.timing_found(torque_ramped);
                if found != points.timing {
                    points.timing = found;
                    points.found_at = points.learnt;
                }
            }
        }
    }

    /// How many points the fits from `q'` alone have learnt from since they
    /// found the torque held they now find.
    pub fn points_since_timing_found(&self) -> u32 {
        self.means.learnt - self.means.found_at
    }

    /// Which torque the step means show the arm held over each step: the
    /// one whose fit explains them and predicts them clearly better than the
    /// others (see the module's documentation), `None` until one does.
    pub fn means_timing(&self) -> Option<TorqueHeld> {
        self.means.timing
    }

    /// The torque's `change` the step just computed replaced by the change
    /// it makes between this step's mean and the next one's beyond the
    /// smooth part, in torque (what [`TorqueResponse::respond`] with the fit
    /// of `held` turns into the jump the next estimate takes out): where the
    /// arm holds over each step the torque computed in it, that change;
    /// where it ramps over the step to it, half the change at this point
    /// less half of it; where it ramps on at the rate of the step before,
    /// two and a half times the change at this point, less half the one
    /// before, less twice it.
    pub fn change_between_means(&self, held: TorqueHeld, change: &mut [f64]) {
        let points = &self.means;
        for ((c, now), before) in change
            .iter_mut()
            .zip(&points.change)
            .zip(&points.change_before)
        {
            *c = match held {
                TorqueHeld::HandedOut | TorqueHeld::OfTheStep => *c,
                TorqueHeld::Ramped => 0.5 * (now - *c),
                TorqueHeld::Extrapolated => 2.5 * now - 0.5 * before - 2.0 * *c,
            };
        }
    }

    /// `change` replaced by `B change`, or by `change / mu` when `B change`
    /// is not what an inverse inertia within the declared bounds can give:
    /// its size, and its component along `change`, must lie within
    /// `[lambda_min / 2, 2 lambda_max]` times the change's size.
    /// `scratch` holds `n` numbers.
    pub fn respond(
        &self,
        held: TorqueHeld,
        change: &mut [f64],
        mu: f64,
        bounds: (f64, f64),
        scratch: &mut [f64],
    ) {
        let n = self.dof();
        let b = match held {
            TorqueHeld::HandedOut => &self.b,
            TorqueHeld::OfTheStep => &self.means.others[0].0,
            TorqueHeld::Ramped => &self.means.others[1].0,
            TorqueHeld::Extrapolated => &self.means.others[2].0,
        };
        let original = &mut scratch[..n];
        original.copy_from_slice(change);
        let (mut size, mut response, mut along) = (0.0, 0.0, 0.0);
        for (i, c) in change.iter_mut().enumerate() {
            *c = b[i * n..(i + 1) * n]
                .iter()
                .zip(original.iter())
                .map(|(b, o)| b * o)
                .sum();
            size += original[i] * original[i];
            response += *c * *c;
            along += *c * original[i];
        }
        let (low, high) = (0.5 * bounds.0 * size, 2.0 * bounds.1 * size);
        let plausible = along >= low && along <= high && response <= 2.0 * bounds.1 * high;
        if size > 0.0 && !plausible {
            for (c, o) in change.iter_mut().zip(original.iter()) {
                *c = o / mu;
            }
        }
    }
}

/// One step of recursive least squares with exponential forgetting over
/// `step`: `B x ~ observed`, `P` its covariance; the squared error `B`
/// predicted `observed` with before it learnt, `None` where `x` is 0 or not a
/// number (nothing learnt). `px` holds `n` numbers.
fn fit(
    b: &mut [f64],
    p: &mut [f64],
    x: &[f64],
    observed: &[f64],
    step: f64,
    px: &mut [f64],
) -> Option<f64> {
    let n = x.len();
    let size: f64 = x.iter().map(|c| c * c).sum();
    if size.is_nan() || size <= 0.0 {
        return None;
    }
    for (i, pxi) in px[..n].iter_mut().enumerate() {
        *pxi = p[i * n..(i + 1) * n]
            .iter()
            .zip(x)
            .map(|(p, c)| p * c)
            .sum();
    }
    let px = &px[..n];
    let forgetting = (-step / TIME_CONSTANT).exp();
    let denominator = forgetting + x.iter().zip(px).map(|(c, p)| c * p).sum::<f64>();
    let mut missed = 0.0;
    for (row, &observed) in b.chunks_exact_mut(n).zip(observed) {
        let predicted: f64 = row.iter().zip(x).map(|(b, c)| b * c).sum();
        missed += (observed - predicted) * (observed - predicted);
        let gain = (observed - predicted) / denominator;
        for (b, p) in row.iter_mut().zip(px) {
            *b += p * gain;
        }
    }
    for (i, row) in p.chunks_exact_mut(n).enumerate() {
        for (p, pj) in row.iter_mut().zip(px) {
            *p = (*p - px[i] * pj / denominator) / forgetting;
        }
    }
    Some(missed)
}
