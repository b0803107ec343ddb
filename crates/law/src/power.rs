//! `|x|^g sign(x)` as `2^(g log2 |x|)` with argument-reduced polynomials,
//! evaluated for a whole batch at once: the law needs `3n` of them per step, and
//! a branch-free loop over independent values runs several of them in flight
//! (and in SIMD lanes) where one `powf` call after another cannot. Within
//! 1e-15 of `powf` relative (tests/power.rs). Zero, subnormal, infinite and NaN
//! `x`, and results beyond the normal range, are recomputed with `powf`.
//!
//! The two polynomials are near-minimax fits rather than truncated Taylor
//! series, which is what keeps them short: `log2` over the reduced mantissa has
//! degree 15 in `t` (error 1e-17) and `2^f` over `|f| <= 0.506` degree 11
//! (relative error 3e-17), against 23 and 14 for series of the same accuracy.
//! They were found by interpolation at Chebyshev nodes in 60-digit arithmetic:
//! `(atanh(sqrt u)/sqrt u - 1)/u` at 7 nodes of `[0, 0.029440]` (then scaled by
//! `2 / ln 2`), `(2^f - 1)/f` at 11 nodes of `[-0.506, 0.506]`.

const SQRT_2: f64 = std::f64::consts::SQRT_2;
const MANTISSA: u64 = (1 << 52) - 1;
const ONE_BITS: u64 = 1023 << 52;
/// Adding 1.5 * 2^52 to `|v| < 2^51` leaves no fraction bits: the sum's low
/// mantissa bits are the nearest integer to `v`.
const SHIFTER: f64 = 6755399441055744.0;

/// `log2 m = t P(t^2)` with `t = (m - 1)/(m + 1)`, for `m` in `[1/sqrt 2, sqrt 2)`
/// (so `t^2 <= 0.02944`); `P(0) = 2 / ln 2`.
const LOG2: [f64; 8] = [
    2.8853900817779268,
    0.961796693925976,
    0.5770780163541346,
    0.41219858389847885,
    0.3205987379521345,
    0.2623236444673447,
    0.22118982877237345,
    0.21087275307216716,
];

/// `2^f = sum EXP2[i] f^i` for `|f| <= 0.506`.
const EXP2: [f64; 12] = [
    1.0,
    std::f64::consts::LN_2,
    0.24022650695910103,
    0.0555041086648216,
    0.009618129107604725,
    0.0013333558146415782,
    0.0001540353044532583,
    1.525273383174957e-05,
    1.321544042600934e-06,
    1.0178061293491388e-07,
    7.073013183146765e-09,
    4.4551883241025514e-10,
];

/// The fast path for one value, and whether it holds (else `powf` decides).
#[inline(always)]
fn fast_power(x: f64, g: f64) -> (f64, bool) {
    let bits = x.abs().to_bits();
    // |x| = m 2^(biased_exponent - 1023) with m in [1, 2). The reduced mantissa is
    // m, or m/2 with k one more, whichever lies in [1/sqrt 2, sqrt 2); t of m/2 is
    // (m - 2)/(m + 2) to the bit, so both divisions start without waiting for
    // the choice.
    let biased_exponent = bits >> 52;
    let m = f64::from_bits((bits & MANTISSA) | ONE_BITS);
    let reduce = m >= SQRT_2;
    let k = f64::from_bits(biased_exponent | 0x4330_0000_0000_0000) - (4503599627370496.0 + 1023.0)
        + if reduce { 1.0 } else { 0.0 };
    let t_of_m = (m - 1.0) / (m + 1.0);
    let t_of_half_m = (m - 2.0) / (m + 2.0);
    let t = if reduce { t_of_half_m } else { t_of_m };
    let u = t * t;
    let u2 = u * u;
    let u4 = u2 * u2;
    let log2_m = t
        * ((LOG2[0] + LOG2[1] * u)
            + u2 * (LOG2[2] + LOG2[3] * u)
            + u4 * ((LOG2[4] + LOG2[5] * u) + u2 * (LOG2[6] + LOG2[7] * u)));
    // g log2|x| = n + f with n an integer. g = g_high + g_low with `g_high` on 26
    // bits: `g_high * k` (|k| < 2^11) is exact, and so is `whole - n`, so f keeps
    // full precision even for |log2 x| ~ 1000. n is rounded from the first term
    // of log2 m only (off by at most 0.0049 g from the full sum), so that it is
    // ready long before the polynomial; |f| <= 0.506 for g <= 1 (the law's
    // exponents are below 1; a larger g widens the range a little).
    let g_high = f64::from_bits(g.to_bits() & !((1u64 << 27) - 1));
    let whole = g_high * k;
    let n_shifted = (whole + (g * LOG2[0]) * t) + SHIFTER;
    let n = n_shifted - SHIFTER;
    let rest = (g - g_high) * k + g * log2_m;
    let f = (whole - n) + rest;
    let f2 = f * f;
    let f4 = f2 * f2;
    let terms_0_to_3 = (EXP2[0] + EXP2[1] * f) + f2 * (EXP2[2] + EXP2[3] * f);
    let terms_4_to_7 = (EXP2[4] + EXP2[5] * f) + f2 * (EXP2[6] + EXP2[7] * f);
    let terms_8_to_11 = (EXP2[8] + EXP2[9] * f) + f2 * (EXP2[10] + EXP2[11] * f);
    let exp2_f = terms_0_to_3 + f4 * (terms_4_to_7 + f4 * terms_8_to_11);
    // 2^n from the low bits of n_shifted, which hold n.
    let scale = f64::from_bits((n_shifted.to_bits().wrapping_add(1023) & 0x7ff) << 52);
    let fast = (exp2_f * scale).copysign(x);
    let trusted = (1..=2046).contains(&biased_exponent) && n.abs() <= 1000.0;
    (fast, trusted)
}

/// `outputs[i] <- |inputs[i]|^exponents[i] sign(inputs[i])` for positive
/// exponents: for `g = a/b` with odd a, b the real branch of `x^(a/b)`.
///
/// Built twice, for the x86-64 baseline (2 lanes) and for AVX2 (4 lanes), and
/// dispatched on the running CPU. No operation is fused, so both give the same
/// bits ([`signed_powers_baseline`] is the first build, whatever the CPU).
/// Inputs and outputs are separate so that the rare values the fast path
/// does not cover are recomputed from their inputs after one branch-free pass.
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn signed_powers(inputs: &[f64], exponents: &[f64], outputs: &mut [f64]) {
    batch(inputs, exponents, outputs)
}

/// [`signed_powers`] as built for the target's baseline, what a CPU without
/// AVX2 runs.
pub fn signed_powers_baseline(inputs: &[f64], exponents: &[f64], outputs: &mut [f64]) {
    batch(inputs, exponents, outputs)
}

#[inline(always)]
fn batch(inputs: &[f64], exponents: &[f64], outputs: &mut [f64]) {
    assert!(
        inputs.len() == exponents.len() && inputs.len() == outputs.len(),
        "one exponent and one output per input"
    );
    let mut all_trusted = true;
    for ((y, &x), &g) in outputs.iter_mut().zip(inputs).zip(exponents) {
        let (fast, trusted) = fast_power(x, g);
        all_trusted &= trusted;
        *y = fast;
    }
    if !all_trusted {
        for ((y, &x), &g) in outputs.iter_mut().zip(inputs).zip(exponents) {
            if !fast_power(x, g).1 {
                *y = x.abs().powf(g).copysign(x);
            }
        }
    }
}

/// One value of [`signed_powers`].
pub fn signed_power(x: f64, g: f64) -> f64 {
    let mut value = [0.0];
    signed_powers(&[x], &[g], &mut value);
    value[0]
}
