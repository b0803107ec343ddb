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
