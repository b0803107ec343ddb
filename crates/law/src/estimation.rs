//! Levant's arbitrary-order robust exact differentiator (Levant 2003; Levant and
//! Livne 2012), in the non-recursive form, sampled with the Taylor terms of
//! Livne and Levant (2014) so that it stays exact at a sampled rate:
//!
//! ```text
//! sigma  = z0 - f
//! z_j   <- sum_{m=0}^{K-j} h^m/m! z_{j+m} - h l_{K-j} L^{(j+1)/(K+1)} |sigma|^{(K-j)/(K+1)} sign(sigma),  j < K
//! z_K   <- z_K - h l_0 L sign(sigma)
//! ```
//!
//! `z_j` estimates `f^(j)` for a signal whose `K`-th derivative is Lipschitz
//! with constant `L` (`|f^(K+1)| <= L`). Without noise the estimates are exact
//! after a finite time up to `O(L h^(K+1-j))`; with noise of size `eps` their
//! error is `O(L^(j/(K+1)) eps^((K+1-j)/(K+1)))`, the best possible order.
//!
//! And [`StepMeans`]: `q''` from the change of `q'` over each step, which
//! uses what the differentiator cannot know: the torque is held over a step
//! and changes only at communication points, by amounts the law knows.

use crate::parameters::AccelerationSource;
use crate::signed_power;
use serde::{Deserialize, Serialize};

/// The highest order with a published parameter set.
pub const MAX_ORDER: usize = 5;

/// `l_0 ... l_K` for each order `K` (Levant and Livne 2012; Shtessel et al. 2014).
const PARAMETERS: [&[f64]; MAX_ORDER] = [
    &[1.1, 1.5],
    &[1.1, 2.12, 2.0],
    &[1.1, 3.06, 4.16, 3.0],
    &[1.1, 4.57, 9.3, 10.03, 5.0],
    &[1.1, 6.75, 20.26, 32.24, 23.72, 8.0],
];

/// A bank of identical differentiators, one per channel (joint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Differentiator {
    order: usize,
    channels: usize,
    /// `l_{K-j} L^{(j+1)/(K+1)}` for `j = 0..=K`.
    gains: Vec<f64>,
    /// `z_0 ... z_K` of each channel, channel after channel.
    z: Vec<f64>,
    started: bool,
}

impl Differentiator {
    /// `order` K in 1..=5 derivatives of `channels` signals whose K-th
    /// derivative has Lipschitz constant `lipschitz` (> 0).
    pub fn new(order: usize, lipschitz: f64, channels: usize) -> Result<Self, String> {
        if !(1..=MAX_ORDER).contains(&order) {
            return Err(format!(
                "differentiator order = {order}: must be 1 to {MAX_ORDER}"
            ));
        }
        if !(lipschitz.is_finite() && lipschitz > 0.0) {
            return Err(format!(
                "Lipschitz constant = {lipschitz}: must be a finite number > 0"
            ));
        }
        let parameters = PARAMETERS[order - 1];
        let gains = (0..=order)
            .map(|j| parameters[order - j] * lipschitz.powf((j + 1) as f64 / (order + 1) as f64))
            .collect();
        Ok(Differentiator {
            order,
            channels,
            gains,
            z: vec![0.0; channels * (order + 1)],
            started: false,
        })
    }

    pub fn order(&self) -> usize {
        self.order
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The estimate of the `derivative`-th derivative of `channel` now.
    pub fn estimate(&self, channel: usize, derivative: usize) -> f64 {
        self.z[channel * (self.order + 1) + derivative]
    }

    /// The estimates of the `derivative`-th derivative of every channel now,
    /// into `out` (one per channel).
    pub fn estimates_into(&self, derivative: usize, out: &mut [f64]) {
        for (channel, value) in out.iter_mut().enumerate() {
            *value = self.estimate(channel, derivative);
        }
    }

    /// Reads the samples `f(t)` (one per channel) and moves the estimates to
    /// `t + h`. Call [`Differentiator::estimate`] before, for the estimates at `t`;
    /// the first sample sets `z_0 = f` and the derivatives to 0.
    pub fn advance(&mut self, samples: &[f64], h: f64) {
        assert_eq!(samples.len(), self.channels, "one sample per channel");
        let k = self.order;
        if !self.started {
            for (channel, &f) in samples.iter().enumerate() {
                self.z[channel * (k + 1)] = f;
            }
            self.started = true;
        }
        let kf = (k + 1) as f64;
        for (channel, &f) in samples.iter().enumerate() {
            let z = &mut self.z[channel * (k + 1)..(channel + 1) * (k + 1)];
            let sigma = z[0] - f;
            for j in 0..=k {
                let mut taylor = z[j];
                let mut factor = 1.0;
                for m in 1..=k - j {
                    factor *= h / m as f64;
                    taylor += factor * z[j + m];
                }
                let shape = if j == k {
                    sigma.signum() * f64::from(sigma != 0.0)
                } else {
                    signed_power(sigma, (k - j) as f64 / kf)
                };
                // Ascending j: the z[j + m] read above are still the values at t.
                z[j] = taylor - h * self.gains[j] * shape;
            }
        }
    }
}

/// `q''` at a communication point, just before the torque changes there, from
/// the velocities at the communication points.
///
/// Over the step `t_(k-1) -> t_k` the torque is held (or ramped), and
/// `b_k = (q'_k - q'_(k-1)) / h_(k-1)` is the mean of `q''` over it: its value
/// at the step's middle to `O(h^2)`. Between two such means `q''` jumps once,
/// at `t_(k-1)`, by `J_(k-1) = M^-1 (v_(k-1) - v_(k-2))`, which the law
/// estimates as `Mh^-1 (v_(k-1) - v_(k-2))` (its report's `qddot_jump`). The
/// means without that jump lie on a smooth curve, carried to the step's end:
///
/// ```text
/// q''(t_k-) = b_k + (h_(k-1) / 2) (b_k - b_(k-1) - J_(k-1)) / ((h_(k-1) + h_(k-2)) / 2)
/// ```
///
/// to `O(h^2)` and to the error of `Mh` times half the torque's change. Noise
/// `eps` on `q'` enters as about `3 eps / h`. The first point gives 0, the
/// second the mean alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepMeans {
    /// `q'` at the last communication point.
    velocity: Vec<f64>,
    /// The mean of `q''` over the step that ended there.
    mean: Vec<f64>,
    /// The step taken from the last point, then the one before it.
    steps: [f64; 2],
    /// Communication points recorded, counted up to 2.
    seen: u8,
}

impl StepMeans {
    pub fn new(channels: usize) -> Self {
        StepMeans {
            velocity: vec![0.0; channels],
            mean: vec![0.0; channels],
            steps: [0.0; 2],
            seen: 0,
        }
    }

    pub fn channels(&self) -> usize {
        self.velocity.len()
    }

    /// The estimate at the communication point where `q'` is `qdot`, into
    /// `out`; `last_jump` is the jump of `q''` the law assumed at the last
    /// point (its report's `qddot_jump`).
    pub fn estimate_into(&self, qdot: &[f64], last_jump: &[f64], out: &mut [f64]) {
        let [last, before] = self.steps;
        for (i, a) in out.iter_mut().enumerate() {
            *a = match self.seen {
                0 => 0.0,
                _ => {
                    let mean = (qdot[i] - self.velocity[i]) / last;
                    if self.seen == 1 {
                        mean
                    } else {
                        let slope = (mean - self.mean[i] - last_jump[i]) / (0.5 * (last + before));
                        mean + 0.5 * last * slope
                    }
                }
            };
        }
    }

    /// Records `q'` at this communication point and the step `h` taken from it.
    pub fn advance(&mut self, qdot: &[f64], h: f64) {
        assert_eq!(qdot.len(), self.channels(), "one velocity per channel");
        if self.seen > 0 {
            for ((mean, v), v_before) in self.mean.iter_mut().zip(qdot).zip(&self.velocity) {
                *mean = (v - v_before) / self.steps[0];
            }
        }
        self.velocity.copy_from_slice(qdot);
        self.steps = [h, self.steps[0]];
        self.seen = (self.seen + 1).min(2);
    }
}

/// The estimator of `q''` an [`AccelerationSource`] other than the input asks for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AccelerationEstimator {
    /// Order 1 on `q'` (its derivative is `q''`; the third derivative jumps
    /// every step, so no higher order is exact).
    Differentiator(Differentiator),
    StepMeans(StepMeans),
}

impl AccelerationEstimator {
    /// The estimator for `source` over `channels` joints (`None` for the
    /// input); `lipschitz` bounds the jerk, for the differentiator.
    pub fn new(
        source: AccelerationSource,
        lipschitz: f64,
        channels: usize,
    ) -> Result<Option<Self>, String> {
        Ok(match source.estimator() {
            None => None,
            Some(AccelerationSource::Differentiator) => Some(
                AccelerationEstimator::Differentiator(Differentiator::new(1, lipschitz, channels)?),
            ),
            Some(_) => Some(AccelerationEstimator::StepMeans(StepMeans::new(channels))),
        })
    }

    pub fn source(&self) -> AccelerationSource {
        match self {
            AccelerationEstimator::Differentiator(_) => AccelerationSource::Differentiator,
            AccelerationEstimator::StepMeans(_) => AccelerationSource::StepMeans,
        }
    }

    pub fn channels(&self) -> usize {
        match self {
            AccelerationEstimator::Differentiator(d) => d.channels(),
            AccelerationEstimator::StepMeans(m) => m.channels(),
        }
    }

    /// `q''` now, into `out`, from `q'` now and the law's `last_jump`.
    pub fn estimate_into(&self, qdot: &[f64], last_jump: &[f64], out: &mut [f64]) {
        match self {
            AccelerationEstimator::Differentiator(d) => d.estimates_into(1, out),
            AccelerationEstimator::StepMeans(m) => m.estimate_into(qdot, last_jump, out),
        }
    }

    /// Reads `q'` now and moves on by the step `h`.
    pub fn advance(&mut self, qdot: &[f64], h: f64) {
        match self {
            AccelerationEstimator::Differentiator(d) => d.advance(qdot, h),
            AccelerationEstimator::StepMeans(m) => m.advance(qdot, h),
        }
    }
}
