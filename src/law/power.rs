//! `|x|^g sign(x)` as `2^(g log2 |x|)` with argument-reduced polynomials,
//! evaluated for a whole batch at once: the law needs `3n` of them per step, and
//! a branch-free loop over independent values runs several of them in flight
//! (and in SIMD lanes) where one `powf` call after another cannot. Within
//! 1e-15 of `powf` relative (tests/power.rs). Zero, subnormal, infinite and NaN
//! `x`, and results beyond the normal range, are recomputed with `powf`.

const SQRT_2: f64 = std::f64::consts::SQRT_2;
const MANTISSA: u64 = (1 << 52) - 1;
const ONE_BITS: u64 = 1023 << 52;
/// Adding 1.5 * 2^52 to `|v| < 2^51` leaves no fraction bits: the sum's low
/// mantissa bits are the nearest integer to `v`.
const SHIFTER: f64 = 6755399441055744.0;

/// The fast path for one value, and whether it holds (else `powf` decides).
#[inline(always)]
fn fast_power(x: f64, g: f64) -> (f64, bool) {
    let magnitude = x.abs();
    let bits = magnitude.to_bits();
    // x = m 2^k with m in [1/sqrt 2, sqrt 2).
    let biased_exponent = bits >> 52;
    let mut m = f64::from_bits((bits & MANTISSA) | ONE_BITS);
    let reduce = m >= SQRT_2;
    m = if reduce { m * 0.5 } else { m };
    let k = f64::from_bits(biased_exponent | 0x4330_0000_0000_0000) - (4503599627370496.0 + 1023.0)
        + if reduce { 1.0 } else { 0.0 };
    // log2 m = (2 / ln 2) atanh(t), t = (m - 1)/(m + 1), |t| <= 0.172; t^2 <= 0.0295.
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let a = 1.0 + t2 * (1.0 / 3.0) + t4 * (1.0 / 5.0 + t2 * (1.0 / 7.0));
    let b = 1.0 / 9.0 + t2 * (1.0 / 11.0) + t4 * (1.0 / 13.0 + t2 * (1.0 / 15.0));
    let c = 1.0 / 17.0 + t2 * (1.0 / 19.0) + t4 * (1.0 / 21.0 + t2 * (1.0 / 23.0));
    let fraction = (2.0 * std::f64::consts::LOG2_E) * t * (a + t8 * (b + t8 * c));
    // g = high + low with `high` on 26 bits: `high * k` (|k| < 2^11) is exact, so the
    // reduced argument keeps full precision even for |log2 x| ~ 1000.
    let high = f64::from_bits(g.to_bits() & !((1u64 << 27) - 1));
    let whole = high * k;
    let n = (whole + SHIFTER) - SHIFTER;
    let f = (whole - n) + ((g - high) * k + g * fraction);
    let shift = (f + SHIFTER) - SHIFTER;
    let n = n + shift;
    // 2^r for r = (f - shift) ln 2, |r| <= 0.347: degree 14, by powers of r.
    let r = (f - shift) * std::f64::consts::LN_2;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p0 = 1.0 + r + r2 * (0.5 + r * (1.0 / 6.0));
    let p1 = 1.0 / 24.0 + r * (1.0 / 120.0) + r2 * (1.0 / 720.0 + r * (1.0 / 5040.0));
    let p2 = 1.0 / 40320.0 + r * (1.0 / 362880.0) + r2 * (1.0 / 3628800.0 + r * (1.0 / 39916800.0));
    let p3 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0) + r2 * (1.0 / 87178291200.0);
    let polynomial = p0 + r4 * p1 + r8 * (p2 + r4 * p3);
    let scale = f64::from_bits(((n + SHIFTER).to_bits().wrapping_add(1023) & 0x7ff) << 52);
    let fast = (polynomial * scale).copysign(x);
    let trusted = (1..=2046).contains(&biased_exponent) && n.abs() <= 1000.0;
    (fast, trusted)
}

/// `values[i] <- |values[i]|^exponents[i] sign(values[i])` for positive exponents:
/// for `g = a/b` with odd a, b the real branch of `x^(a/b)`.
///
/// Built twice, for the x86-64 baseline (2 lanes) and for AVX2 (4 lanes), and
/// dispatched on the running CPU. No operation is fused, so both give the same
/// bits.
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn signed_powers(values: &mut [f64], exponents: &[f64]) {
    assert_eq!(values.len(), exponents.len(), "one exponent per value");
    for (chunk, chunk_exponents) in values.chunks_mut(64).zip(exponents.chunks(64)) {
        let mut untrusted = 0u64;
        for (lane, (x, &g)) in chunk.iter_mut().zip(chunk_exponents).enumerate() {
            let (fast, trusted) = fast_power(*x, g);
            untrusted |= u64::from(!trusted) << lane;
            *x = if trusted { fast } else { *x };
        }
        while untrusted != 0 {
            let lane = untrusted.trailing_zeros() as usize;
            chunk[lane] = chunk[lane]
                .abs()
                .powf(chunk_exponents[lane])
                .copysign(chunk[lane]);
            untrusted &= untrusted - 1;
        }
    }
}

/// One value of [`signed_powers`].
pub fn signed_power(x: f64, g: f64) -> f64 {
    let mut value = [x];
    signed_powers(&mut value, &[g]);
    value[0]
}
