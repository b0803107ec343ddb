//! The law's fast `|x|^g sign(x)` against `powf`.

use ftc_law::{signed_power, Exponents};
use rand::{rngs::StdRng, Rng, SeedableRng};

fn reference(x: f64, g: f64) -> f64 {
    x.abs().powf(g).copysign(x)
}

#[test]
fn agrees_with_powf_to_a_few_ulp_over_the_whole_range() {
    let mut rng = StdRng::seed_from_u64(5);
    let exponents = Exponents::from_pair(7, 9);
    let mut worst = 0.0f64;
    for _ in 0..200_000 {
        let x = rng.random_range(-300.0..300.0f64).exp2()
            * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        for g in [
            exponents.alpha1,
            exponents.alpha2,
            exponents.alpha3,
            rng.random_range(0.01..1.0),
        ] {
            let (ours, theirs) = (signed_power(x, g), reference(x, g));
            let relative = ((ours - theirs) / theirs).abs();
            worst = worst.max(relative);
            assert!(
                relative < 1e-15,
                "x = {x:e}, g = {g}: {ours:e} vs {theirs:e} ({relative:e})"
            );
        }
    }
    println!("worst relative difference {worst:e}");
}

#[test]
fn special_values() {
    for g in [0.5384615384615384, 7.0 / 9.0, 1.0] {
        assert_eq!(signed_power(0.0, g), 0.0);
        assert_eq!(signed_power(-0.0, g), 0.0);
        assert_eq!(signed_power(1.0, g), 1.0);
        assert_eq!(signed_power(-1.0, g), -1.0);
        assert_eq!(signed_power(f64::INFINITY, g), f64::INFINITY);
        assert_eq!(signed_power(f64::NEG_INFINITY, g), f64::NEG_INFINITY);
        assert!(signed_power(f64::NAN, g).is_nan());
        for x in [5e-324, -1e-310, f64::MIN_POSITIVE, f64::MAX, -f64::MAX] {
            let (ours, theirs) = (signed_power(x, g), reference(x, g));
            assert!(
                ours == theirs || ((ours - theirs) / theirs).abs() < 5e-15,
                "x = {x:e}: {ours:e} vs {theirs:e}"
            );
        }
    }
    assert!(
        (signed_power(-8.0, 1.0 / 3.0) + 2.0).abs() < 1e-15,
        "the real branch of a cube root"
    );
}

#[test]
fn a_batch_recomputes_only_the_values_outside_the_fast_path() {
    use ftc_law::signed_powers;
    let inputs = [
        0.3,
        -2.5e-3,
        0.0,
        7.0,
        -5e-324,
        1e-3,
        f64::INFINITY,
        -0.9,
        f64::NAN,
        4e300,
        -1e-300,
    ];
    let exponents: Vec<f64> = (0..inputs.len())
        .map(|i| [7.0 / 9.0, 7.0 / 11.0, 7.0 / 13.0][i % 3])
        .collect();
    let mut outputs = vec![0.0; inputs.len()];
    signed_powers(&inputs, &exponents, &mut outputs);
    for ((&x, &g), &y) in inputs.iter().zip(&exponents).zip(&outputs) {
        let theirs = reference(x, g);
        assert!(
            y.to_bits() == theirs.to_bits() || ((y - theirs) / theirs).abs() < 1e-15,
            "x = {x:e}, g = {g}: {y:e} vs {theirs:e}"
        );
        assert_eq!(
            y.to_bits(),
            signed_power(x, g).to_bits(),
            "x = {x:e}: batch and single value differ"
        );
    }
}

/// The build the running CPU dispatches to (AVX2 where it has it) and the
/// baseline build give the same bits, batch lengths 1 to 40 covering every
/// lane remainder.
#[test]
fn both_builds_give_the_same_bits() {
    use ftc_law::{signed_powers, signed_powers_baseline};
    #[cfg(target_arch = "x86_64")]
    println!(
        "dispatched build: {}",
        if std::is_x86_feature_detected!("avx2") {
            "AVX2"
        } else {
            "baseline (this CPU has no AVX2: the two calls run the same code)"
        }
    );
    let mut rng = StdRng::seed_from_u64(11);
    let mut compared = 0;
    for _ in 0..5_000 {
        let n = rng.random_range(1..=40);
        let inputs: Vec<f64> = (0..n)
            .map(|_| {
                rng.random_range(-60.0..60.0f64).exp2()
                    * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
            })
            .collect();
        let exponents: Vec<f64> = (0..n).map(|_| rng.random_range(0.05..1.0)).collect();
        let (mut dispatched, mut baseline) = (vec![0.0; n], vec![0.0; n]);
        signed_powers(&inputs, &exponents, &mut dispatched);
        signed_powers_baseline(&inputs, &exponents, &mut baseline);
        for (a, b) in dispatched.iter().zip(&baseline) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a:e} against {b:e}");
        }
        compared += n;
    }
    println!("{compared} values, the same bits");
}
