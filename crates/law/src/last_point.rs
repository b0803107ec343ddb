//! The signals at the last communication point, against which the estimators
//! that learn from one step of `q'` and `q''` weigh the next point.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LastPoint {
    /// `q'`, the `q''` handed there, and the torque's change there.
    pub qdot: Vec<f64>,
    pub qddot: Vec<f64>,
    pub change: Vec<f64>,
    /// The step taken from it.
    pub step: f64,
    /// A point has been recorded.
    pub recorded: bool,
}

impl LastPoint {
    pub fn new(n: usize) -> Self {
        LastPoint {
            qdot: vec![0.0; n],
            qddot: vec![0.0; n],
            change: vec![0.0; n],
            step: 0.0,
            recorded: false,
        }
    }

    /// Every vector has `n` entries (checked on a restored state).
    pub fn fits(&self, n: usize) -> bool {
        [&self.qdot, &self.qddot, &self.change]
            .iter()
            .all(|v| v.len() == n)
    }

    /// Becomes a copy of `other` without allocating.
    pub fn copy_from(&mut self, other: &LastPoint) {
        self.qdot.copy_from_slice(&other.qdot);
        self.qddot.copy_from_slice(&other.qddot);
        self.change.copy_from_slice(&other.change);
        self.step = other.step;
        self.recorded = other.recorded;
    }

    /// Records a point and `h`, the step to be taken from it.
    pub fn record(&mut self, qdot: &[f64], qddot: &[f64], change: &[f64], h: f64) {
        self.qdot.copy_from_slice(qdot);
        self.qddot.copy_from_slice(qddot);
        self.change.copy_from_slice(change);
        self.step = h;
        self.recorded = true;
    }
}
