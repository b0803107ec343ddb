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
    /// docs/law.md section 7: `(0.5 sin t, 0.4 sin 1.5t)`.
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

/// The shape of a rest-to-rest motion, `s(tau)` from 0 to 1 over `tau` in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Profile {
    /// Degree 7: velocity, acceleration and jerk vanish at both ends, so `q_d` is C^3.
    #[default]
    Smooth,
    /// Degree 5, the minimum-jerk motion: velocity and acceleration vanish at
    /// both ends; the jerk jumps there (bounded), so `v'` jumps and `v` does not.
    MinimumJerk,
}

impl Profile {
    /// `s` and its first three derivatives in `tau`.
    fn shape(self, tau: f64) -> [f64; 4] {
        let (t2, t3) = (tau * tau, tau * tau * tau);
        match self {
            Profile::Smooth => [
                t2 * t2 * (35.0 - 84.0 * tau + 70.0 * t2 - 20.0 * t3),
                140.0 * t3 * (1.0 - tau).powi(3),
                420.0 * t2 * (1.0 - tau).powi(2) * (1.0 - 2.0 * tau),
                840.0 * tau * (1.0 - tau) * (1.0 - 5.0 * tau + 5.0 * t2),
            ],
            Profile::MinimumJerk => [
                t3 * (10.0 - 15.0 * tau + 6.0 * t2),
                30.0 * t2 * (1.0 - tau).powi(2),
                60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau),
                60.0 * (1.0 - 6.0 * tau + 6.0 * t2),
            ],
        }
    }
}

/// Rest-to-rest motion from `start` to `goal` over `[t_start, t_start + duration]`
/// along `profile`; held at the ends outside the motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointToPoint {
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub t_start: f64,
    pub duration: f64,
    pub profile: Profile,
}

impl Reference for PointToPoint {
    fn dof(&self) -> usize {
        self.start.len()
    }

    fn sample_into(&self, t: f64, out: &mut ReferenceSample) {
        let tau = ((t - self.t_start) / self.duration).clamp(0.0, 1.0);
        let moving = t > self.t_start && t < self.t_start + self.duration;
        let [shape, d1, d2, d3] = self.profile.shape(tau);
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

/// `q_d` through given samples `(t_k, q_d(t_k))`: a natural cubic spline per
/// joint, so `q_d` is C^2 and its third derivative is piecewise constant (it
/// jumps at the samples, which makes `v'` jump and leaves `v` continuous).
/// Held at the end values outside the sampled span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Samples", into = "Samples")]
pub struct Sampled {
    times: Vec<f64>,
    /// `values[k][i]`: joint `i` at `times[k]`.
    values: Vec<Vec<f64>>,
    /// The spline's second derivatives at the samples, same layout.
    curvatures: Vec<Vec<f64>>,
}

/// The samples a [`Sampled`] reference is made from, as it is stored.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Samples {
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl TryFrom<Samples> for Sampled {
    type Error = String;

    fn try_from(samples: Samples) -> Result<Self, String> {
        Sampled::new(samples.times, samples.values)
    }
}

impl From<Sampled> for Samples {
    fn from(sampled: Sampled) -> Self {
        Samples {
            times: sampled.times,
            values: sampled.values,
        }
    }
}

impl Sampled {
    /// At least two samples, times strictly increasing, every row `n` wide.
    pub fn new(times: Vec<f64>, values: Vec<Vec<f64>>) -> Result<Self, String> {
        let count = times.len();
        if count < 2 || values.len() != count {
            return Err(format!(
                "needs at least 2 samples with one row each, found {count} times and {} rows",
                values.len()
            ));
        }
        let n = values[0].len();
        if let Some(k) = values.iter().position(|row| row.len() != n) {
            return Err(format!(
                "sample {} has {} joints, the first has {n}",
                k + 1,
                values[k].len()
            ));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(format!(
                "times must increase strictly: sample {} at t = {} follows t = {}",
                k + 2,
                times[k + 1],
                times[k]
            ));
        }
        // The natural spline's tridiagonal system, by the Thomas algorithm.
        let mut curvatures = vec![vec![0.0; n]; count];
        let mut diagonal = vec![1.0; count];
        let mut upper = vec![0.0; count];
        let mut right = vec![0.0; count];
        for joint in 0..n {
            for k in 1..count - 1 {
                let (before, after) = (times[k] - times[k - 1], times[k + 1] - times[k]);
                diagonal[k] = (before + after) / 3.0;
                upper[k] = after / 6.0;
                right[k] = (values[k + 1][joint] - values[k][joint]) / after
                    - (values[k][joint] - values[k - 1][joint]) / before;
                if k > 1 {
                    let factor = (before / 6.0) / diagonal[k - 1];
                    diagonal[k] -= factor * upper[k - 1];
                    right[k] -= factor * right[k - 1];
                }
            }
            for k in (1..count - 1).rev() {
                curvatures[k][joint] =
                    (right[k] - upper[k] * curvatures[k + 1][joint]) / diagonal[k];
            }
        }
        Ok(Sampled {
            times,
            values,
            curvatures,
        })
    }

    /// The sampled span `(first, last)` of times.
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }
}

impl Reference for Sampled {
    fn dof(&self) -> usize {
        self.values[0].len()
    }

    fn sample_into(&self, t: f64, out: &mut ReferenceSample) {
        let (first, last) = self.span();
        let clamped = t.clamp(first, last);
        let inside = t > first && t < last;
        let k = self
            .times
            .partition_point(|&tk| tk <= clamped)
            .clamp(1, self.times.len() - 1)
            - 1;
        let width = self.times[k + 1] - self.times[k];
        let a = (self.times[k + 1] - clamped) / width;
        let b = 1.0 - a;
        for i in 0..self.dof() {
            let (y0, y1) = (self.values[k][i], self.values[k + 1][i]);
            let (m0, m1) = (self.curvatures[k][i], self.curvatures[k + 1][i]);
            out.q[i] = a * y0
                + b * y1
                + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * width * width / 6.0;
            let derivatives = [
                (y1 - y0) / width
                    + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * width / 6.0,
                a * m0 + b * m1,
                (m1 - m0) / width,
            ];
            let [qdot, qddot, qdddot] = if inside { derivatives } else { [0.0; 3] };
            (out.qdot[i], out.qddot[i], out.qdddot[i]) = (qdot, qddot, qdddot);
        }
    }
}

/// The trajectories a scenario can name, as data (a trajectory FMU packages one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Trajectory {
    Sines(Sinusoids),
    PointToPoint(PointToPoint),
    Sampled(Sampled),
}

impl Reference for Trajectory {
    fn dof(&self) -> usize {
        match self {
            Trajectory::Sines(r) => r.dof(),
            Trajectory::PointToPoint(r) => r.dof(),
            Trajectory::Sampled(r) => r.dof(),
        }
    }

    fn sample_into(&self, t: f64, out: &mut ReferenceSample) {
        match self {
            Trajectory::Sines(r) => r.sample_into(t, out),
            Trajectory::PointToPoint(r) => r.sample_into(t, out),
            Trajectory::Sampled(r) => r.sample_into(t, out),
        }
    }
}
