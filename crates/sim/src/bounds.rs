//! The bounds the law needs, estimated for a known arm by sampling its workspace:
//! the eigenvalue bounds of `M^-1` (docs/law.md section 2), the coefficients `c3, c4, c5`
//! of (5), and the `rho` that a nominal model of the arm achieves.

use super::plant::Plant;
use ftc_law::{InertiaEstimate, Parameters};
use nalgebra::{DMatrix, DVector};
use rand::{rngs::StdRng, Rng, SeedableRng};
use serde::Serialize;

/// Sampled extremes; a safety margin is the caller's choice ([`ArmBounds::with_margin`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArmBounds {
    pub lambda_min_inv_m: f64,
    pub lambda_max_inv_m: f64,
    pub c3: f64,
    pub c4: f64,
    pub c5: f64,
}

impl ArmBounds {
    /// Widens every bound by `factor` (> 1): eigenvalue bounds outwards, the
    /// coefficients upwards.
    pub fn with_margin(self, factor: f64) -> Self {
        ArmBounds {
            lambda_min_inv_m: self.lambda_min_inv_m / factor,
            lambda_max_inv_m: self.lambda_max_inv_m * factor,
            c3: self.c3 * factor,
            c4: self.c4 * factor,
            c5: self.c5 * factor,
        }
    }

    /// `rho` of the scalar estimate `mu I` these bounds give.
    pub fn scalar_rho(&self) -> f64 {
        (self.lambda_max_inv_m - self.lambda_min_inv_m)
            / (self.lambda_max_inv_m + self.lambda_min_inv_m)
    }
}

fn random_configuration(rng: &mut StdRng, limits: &[(f64, f64)]) -> Vec<f64> {
    limits
        .iter()
        .map(|&(lower, upper)| rng.random_range(lower..upper))
        .collect()
}

fn random_unit_vector(rng: &mut StdRng, n: usize) -> DVector<f64> {
    loop {
        let x = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        let length = x.norm();
        if length > 1e-3 {
            return x / length;
        }
    }
}

/// The eigenvalue bounds of `M^-1` over `samples` random configurations.
pub fn inverse_inertia_eigenvalue_bounds(
    plant: &dyn Plant,
    samples: usize,
    seed: u64,
) -> (f64, f64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let limits = plant.joint_limits();
    let (mut lambda_min, mut lambda_max) = (f64::INFINITY, 0.0f64);
    for _ in 0..samples {
        let q = random_configuration(&mut rng, &limits);
        let eigenvalues = plant.inertia(&q).symmetric_eigenvalues();
        lambda_min = lambda_min.min(1.0 / eigenvalues.max());
        lambda_max = lambda_max.max(1.0 / eigenvalues.min());
    }
    (lambda_min, lambda_max)
}

/// Samples `F = M' q'' + H' + G'` (the disturbance left out: its part is
/// `alpha1(t)`) term by term with unit `q'` and `q''`:
/// `c3` bounds the part bilinear in `(q', q'')`, `c4` the part cubic in `q'`,
/// `c5` the part linear in `q'`.
pub fn estimate(plant: &dyn Plant, samples: usize, seed: u64) -> ArmBounds {
    let (lambda_min_inv_m, lambda_max_inv_m) =
        inverse_inertia_eigenvalue_bounds(plant, samples, seed);
    let mut rng = StdRng::seed_from_u64(seed.wrapping_add(1));
    let n = plant.dof();
    let limits = plant.joint_limits();
    let (mut c3, mut c4, mut c5) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..samples {
        let q = random_configuration(&mut rng, &limits);
        let qdot = random_unit_vector(&mut rng, n);
        let qddot = random_unit_vector(&mut rng, n);
        let rate = plant.bias_rate(&q, qdot.as_slice(), qddot.as_slice());
        c3 = c3.max(rate.bilinear.norm());
        c4 = c4.max(rate.cubic.norm());
        c5 = c5.max(rate.linear.norm());
    }
    ArmBounds {
        lambda_min_inv_m,
        lambda_max_inv_m,
        c3,
        c4,
        c5,
    }
}

/// `n` factors drawn uniformly from `[low, high]`, reproducible from `seed`:
/// the mass errors of a nominal model.
pub fn random_scales(n: usize, low: f64, high: f64, seed: u64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(low..=high)).collect()
}

/// The largest `||M^-1 M_hat - I||` (spectral norm) over `samples` random
/// configurations, `M` from `plant` and `M_hat` from `nominal`.
pub fn nominal_model_rho(plant: &dyn Plant, nominal: &dyn Plant, samples: usize, seed: u64) -> f64 {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = plant.dof();
    let limits = plant.joint_limits();
    (0..samples)
        .map(|_| {
            let q = random_configuration(&mut rng, &limits);
            let inverse = plant
                .inertia(&q)
                .try_inverse()
                .expect("the inertia matrix is invertible");
            let error = inverse * nominal.inertia(&q) - DMatrix::identity(n, n);
            error.singular_values().max()
        })
        .fold(0.0, f64::max)
}

/// `(c1, c2)` with `||H(q, q')|| <= c1 ||q'||^2` and `||G(q)|| <= c2`, sampled
/// (the bound a first-order sliding mode needs on the forces it must dominate).
pub fn force_bounds(plant: &dyn Plant, samples: usize, seed: u64) -> (f64, f64) {
    let mut rng = StdRng::seed_from_u64(seed.wrapping_add(2));
    let n = plant.dof();
    let limits = plant.joint_limits();
    let (mut c1, mut c2) = (0.0f64, 0.0f64);
    for _ in 0..samples {
        let q = random_configuration(&mut rng, &limits);
        let qdot = random_unit_vector(&mut rng, n);
        c1 = c1.max(plant.coriolis_centrifugal(&q, qdot.as_slice()).norm());
        c2 = c2.max(plant.gravity(&q).norm());
    }
    (c1, c2)
}

/// A working parameter set for `arm` over `[0, horizon]`: the bounds sampled
/// over its workspace and widened by `margin` (returned too), then
/// [`parameters_from_bounds`].
pub fn parameters_for(
    arm: &dyn Plant,
    horizon: f64,
    samples: usize,
    margin: f64,
    base: &Parameters,
) -> (Parameters, ArmBounds) {
    let widened = estimate(arm, samples, 7).with_margin(margin);
    (
        parameters_from_bounds(arm, &widened, horizon, base),
        widened,
    )
}

/// `base` with the arm's bounds: the eigenvalue bounds and `c3, c4, c5` from
/// `bounds`, the disturbance's `alpha1` from its derivative bound, its
/// `q`-dependent part added to `c5`.
pub fn parameters_from_bounds(
    arm: &dyn Plant,
    bounds: &ArmBounds,
    horizon: f64,
    base: &Parameters,
) -> Parameters {
    let disturbance = arm.disturbance_law();
    let (alpha1_0, alpha1_1) = disturbance.derivative_bound(horizon);
    Parameters {
        lambda_min_inv_m: bounds.lambda_min_inv_m,
        lambda_max_inv_m: bounds.lambda_max_inv_m,
        c3: bounds.c3,
        c4: bounds.c4,
        c5: bounds.c5 + disturbance.velocity_gain(),
        alpha1_0,
        alpha1_1,
        inertia_estimate: InertiaEstimate::Scalar,
        ..base.clone()
    }
}
