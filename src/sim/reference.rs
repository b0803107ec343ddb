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
    fn sample(&self, t: f64) -> ReferenceSample;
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

    fn sample(&self, t: f64) -> ReferenceSample {
        let n = self.dof();
        let mut r = ReferenceSample {
            q: vec![0.0; n],
            qdot: vec![0.0; n],
            qddot: vec![0.0; n],
            qdddot: vec![0.0; n],
        };
        for i in 0..n {
            let (a, w) = (self.amplitudes[i], self.frequencies[i]);
            let (sin, cos) = (w * t + self.phases[i]).sin_cos();
            r.q[i] = self.offsets[i] + a * sin;
            r.qdot[i] = a * w * cos;
            r.qddot[i] = -a * w * w * sin;
            r.qdddot[i] = -a * w * w * w * cos;
        }
        r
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

    fn sample(&self, t: f64) -> ReferenceSample {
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
        let along = |f: f64, k: i32| -> Vec<f64> {
            self.start
                .iter()
                .zip(&self.goal)
                .map(|(a, b)| (b - a) * f * scale.powi(k))
                .collect()
        };
        ReferenceSample {
            q: self
                .start
                .iter()
                .zip(&self.goal)
                .map(|(a, b)| a + (b - a) * shape)
                .collect(),
            qdot: along(d1, 1),
            qddot: along(d2, 2),
            qdddot: along(d3, 3),
        }
    }
}
