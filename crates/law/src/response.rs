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

use crate::last_point::LastPoint;
use serde::{Deserialize, Serialize};

/// s: how long the fit remembers, so that it follows `M^-1(q)` as the arm moves.
pub const TIME_CONSTANT: f64 = 0.2;
/// The fit's starting covariance, per unit of torque change squared: large,
/// so that the first jumps outweigh the starting `I / mu`.
const INITIAL_COVARIANCE: f64 = 100.0;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TorqueResponse {
    /// `B` and the fit's covariance `P`, row-major `n x n`.
    b: Vec<f64>,
    p: Vec<f64>,
    last: LastPoint,
}

impl TorqueResponse {
    /// The fit for `n` joints, starting from `I / mu`.
    pub fn new(n: usize, mu: f64) -> Self {
        let mut response = TorqueResponse {
            b: vec![0.0; n * n],
            p: vec![0.0; n * n],
            last: LastPoint::new(n),
        };
        for i in 0..n {
            response.b[i * n + i] = 1.0 / mu;
            response.p[i * n + i] = INITIAL_COVARIANCE;
        }
        response
    }

    pub fn dof(&self) -> usize {
        self.last.qdot.len()
    }

    /// Every vector has the length `n` asks for (checked on a restored state).
    pub fn fits(&self, n: usize) -> bool {
        self.b.len() == n * n && self.p.len() == n * n && self.last.fits(n)
    }

    /// Becomes a copy of `other` without allocating.
    pub fn copy_from(&mut self, other: &TorqueResponse) {
        self.b.copy_from_slice(&other.b);
        self.p.copy_from_slice(&other.p);
        self.last.copy_from(&other.last);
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
        let last = &self.last;
        let x = &last.change;
        let size: f64 = x.iter().map(|c| c * c).sum();
        if size.is_nan() || size <= 0.0 {
            return;
        }
        let (px, jump) = scratch[..2 * n].split_at_mut(n);
        for i in 0..n {
            let mean = (qdot[i] - last.qdot[i]) / last.step;
            jump[i] = 2.0 * mean - qddot[i] - last.qddot[i];
            px[i] = self.p[i * n..(i + 1) * n]
                .iter()
                .zip(x)
                .map(|(p, c)| p * c)
                .sum();
        }
        let forgetting = (-last.step / TIME_CONSTANT).exp();
        let denominator = forgetting + x.iter().zip(px.iter()).map(|(c, p)| c * p).sum::<f64>();
        for (row, &observed) in self.b.chunks_exact_mut(n).zip(jump.iter()) {
            let predicted: f64 = row.iter().zip(x).map(|(b, c)| b * c).sum();
            let gain = (observed - predicted) / denominator;
            for (b, p) in row.iter_mut().zip(px.iter()) {
                *b += p * gain;
            }
        }
        for (i, row) in self.p.chunks_exact_mut(n).enumerate() {
            for (p, pj) in row.iter_mut().zip(px.iter()) {
                *p = (*p - px[i] * pj / denominator) / forgetting;
            }
        }
    }

    /// `change` replaced by `B change`, or by `change / mu` when `B change`
    /// is not what an inverse inertia within the declared bounds can give:
    /// its size, and its component along `change`, must lie within
    /// `[lambda_min / 2, 2 lambda_max]` times the change's size.
    /// `scratch` holds `n` numbers.
    pub fn respond(&self, change: &mut [f64], mu: f64, bounds: (f64, f64), scratch: &mut [f64]) {
        let n = self.dof();
        let original = &mut scratch[..n];
        original.copy_from_slice(change);
        let (mut size, mut response, mut along) = (0.0, 0.0, 0.0);
        for (i, c) in change.iter_mut().enumerate() {
            *c = self.b[i * n..(i + 1) * n]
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
