//! Desired trajectories `q_d(t)` in C^3, with their first three derivatives.

use serde::{Deserialize, Serialize};

/// `q_d` and its derivatives at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSample {
    pub q: Vec<f64>,
    pub qdot: Vec<f64>,
    pub qddot: Vec<f64>,
    pub qdddot: Vec<f64>,
}

pub trait Reference {
    fn dof(&self) -> usize;
    /// Writes `q_d(t)` and its derivatives into `out` (each of `n` entries).
    fn sample_into(&self, t: f64, out: &mut ReferenceSample);

    fn sample(&self, t: f64) -> ReferenceSample {
        let mut out = ReferenceSample::zeros(self.dof());
        self.sample_into(t, &mut out);
        out
    }
}

impl ReferenceSample {
    pub fn zeros(n: usize) -> Self {
        ReferenceSample {
            q: vec![0.0; n],
            qdot: vec![0.0; n],
            qddot: vec![0.0; n],
            qdddot: vec![0.0; n],
        }
    }
}

/// `q_d,i(t) = offset_i + amplitude_i sin(frequency_i t + phase_i)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sinusoids {
    pub offsets: Vec<f64>,
    pub amplitudes: Vec<f64>,
    pub frequencies: Vec<f64>,
    pub phases: Vec<f64>,
}

impl Sinusoids {
    /// controller.md section 7: `(0.5 sin t, 0.4 sin 1.5t)`.
    pub fn section7() -> Self {
        Sinusoids {
            offsets: vec![0.0, 0.0],
            amplitudes: vec![0.5, 0.4],
            frequencies: vec![1.0, 1.5],
            phases: vec![0.0, 0.0],
        }
    }
}

impl Reference for Sinusoids {
    fn dof(&self) -> usize {
        self.amplitudes.len()
    }

    fn sample_into(&self, t: f64, r: &mut ReferenceSample) {
        for i in 0..self.dof() {
            let (a, w) = (self.amplitudes[i], self.frequencies[i]);
            let (sin, cos) = (w * t + self.phases[i]).sin_cos();
            r.q[i] = self.offsets[i] + a * sin;
            r.qdot[i] = a * w * cos;
            r.qddot[i] = -a * w * w * sin;
            r.qdddot[i] = -a * w * w * w * cos;
        }
    }
}

/// Rest-to-rest motion from `start` to `goal` over `[t_start, t_start + duration]`
/// along the degree-7 polynomial whose velocity, acceleration and jerk vanish at
/// both ends, so the reference stays C^3; held at the ends outside the motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointToPoint {
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub t_start: f64,
    pub duration: f64,
}

impl Reference for PointToPoint {
    fn dof(&self) -> usize {
        self.start.len()
    }

    fn sample_into(&self, t: f64, out: &mut ReferenceSample) {
        let tau = ((t - self.t_start) / self.duration).clamp(0.0, 1.0);
        let moving = t > self.t_start && t < self.t_start + self.duration;
        // s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 and its derivatives.
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let shape = t2 * t2 * (35.0 - 84.0 * tau + 70.0 * t2 - 20.0 * t3);
        let d1 = 140.0 * t3 * (1.0 - tau).powi(3);
        let d2 = 420.0 * t2 * (1.0 - tau).powi(2) * (1.0 - 2.0 * tau);
        let d3 = 840.0 * tau * (1.0 - tau) * (1.0 - 5.0 * tau + 5.0 * t2);
        let (d1, d2, d3) = if moving {
            (d1, d2, d3)
        } else {
            (0.0, 0.0, 0.0)
        };
        let scale = 1.0 / self.duration;
        for (i, (a, b)) in self.start.iter().zip(&self.goal).enumerate() {
            let distance = b - a;
            out.q[i] = a + distance * shape;
            out.qdot[i] = distance * d1 * scale;
            out.qddot[i] = distance * d2 * scale * scale;
            out.qdddot[i] = distance * d3 * scale * scale * scale;
        }
    }
}
