//! The robust exact differentiator against signals with known derivatives.

use ftc_law::estimation::Differentiator;

/// `f = a sin(w t)`: derivatives known; `|f^(K+1)| <= a w^(K+1)`.
fn derivative(a: f64, w: f64, j: usize, t: f64) -> f64 {
    let phase = w * t + j as f64 * std::f64::consts::FRAC_PI_2;
    a * w.powi(j as i32) * phase.sin()
}

/// Largest error of each estimate over `[from, to]`, sampling every `h`.
fn errors(order: usize, h: f64, noise: f64, from: f64, to: f64) -> Vec<f64> {
    let (a, w) = (1.0f64, 2.0f64);
    let lipschitz = 1.2 * a * w.powi(order as i32 + 1);
    let mut d = Differentiator::new(order, lipschitz, 1).unwrap();
    let mut worst = vec![0.0f64; order + 1];
    let mut k = 0usize;
    // A deterministic noise of amplitude `noise`.
    let mut state = 0x2545f4914f6cdd1du64;
    loop {
        let t = k as f64 * h;
        if t > to {
            break;
        }
        if t >= from {
            for (j, w_j) in worst.iter_mut().enumerate() {
                *w_j = w_j.max((d.estimate(0, j) - derivative(a, w, j, t)).abs());
            }
        }
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let uniform = (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        d.advance(&[derivative(a, w, 0, t) + noise * uniform], h);
        k += 1;
    }
    worst
}

#[test]
fn converges_in_finite_time_to_the_exact_derivatives() {
    for order in 1..=5 {
        let h = 1e-4;
        let late = errors(order, h, 0.0, 8.0, 12.0);
        // Exact up to the sampling, O(L h^(K+1-j)), and up to rounding, which acts
        // as a noise of about 1e-14: O(L^(j/(K+1)) eps^((K+1-j)/(K+1))).
        let lipschitz = 1.2 * 2f64.powi(order as i32 + 1);
        let kf = (order + 1) as f64;
        for (j, error) in late.iter().enumerate() {
            let sampling = lipschitz * h.powi((order + 1 - j) as i32);
            let rounding =
                lipschitz.powf(j as f64 / kf) * 1e-14f64.powf((order + 1 - j) as f64 / kf);
            let bound = 10.0 * (sampling + rounding);
            assert!(
                *error <= bound,
                "order {order}, derivative {j}: error {error:e} > {bound:e}"
            );
        }
    }
}

#[test]
fn accuracy_scales_with_the_sampling_step_as_the_theory_says() {
    let order = 2;
    let coarse = errors(order, 1e-3, 0.0, 8.0, 12.0);
    let fine = errors(order, 1e-4, 0.0, 8.0, 12.0);
    // z2 (the second derivative) error ~ h^1: ten times finer, about ten times smaller.
    let ratio = coarse[2] / fine[2];
    assert!(
        ratio > 5.0,
        "z2 errors {:e} and {:e}: ratio {ratio}",
        coarse[2],
        fine[2]
    );
    let ratio = coarse[1] / fine[1];
    assert!(
        ratio > 30.0,
        "z1 errors {:e} and {:e}: ratio {ratio}",
        coarse[1],
        fine[1]
    );
}

#[test]
fn with_noise_the_error_follows_the_optimal_order() {
    // |z_j - f^(j)| ~ eps^((K+1-j)/(K+1)): for K = 2, j = 1 the exponent is 2/3.
    let order = 2;
    let large = errors(order, 1e-5, 1e-3, 8.0, 10.0);
    let small = errors(order, 1e-5, 1e-6, 8.0, 10.0);
    let exponent = (large[1] / small[1]).log10() / 3.0;
    assert!(
        (exponent - 2.0 / 3.0).abs() < 0.2,
        "z1 error exponent {exponent} (errors {:e}, {:e})",
        large[1],
        small[1]
    );
    let exponent = (large[2] / small[2]).log10() / 3.0;
    assert!(
        (exponent - 1.0 / 3.0).abs() < 0.2,
        "z2 error exponent {exponent} (errors {:e}, {:e})",
        large[2],
        small[2]
    );
}

#[test]
fn refuses_bad_parameters() {
    assert!(Differentiator::new(0, 1.0, 1)
        .unwrap_err()
        .contains("order = 0"));
    assert!(Differentiator::new(6, 1.0, 1)
        .unwrap_err()
        .contains("1 to 5"));
    assert!(Differentiator::new(2, 0.0, 1)
        .unwrap_err()
        .contains("Lipschitz constant = 0"));
    assert!(Differentiator::new(2, f64::NAN, 1)
        .unwrap_err()
        .contains("NaN"));
}
