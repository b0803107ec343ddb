//! The plant and reference models against independent formulas.

use ftc_sim::bounds;
use ftc_sim::plant::{Disturbance, PlanarArm, Plant};
use ftc_sim::reference::{PointToPoint, Profile, Reference, Sampled, Sinusoids};
use nalgebra::{DMatrix, DVector};

/// The closed-form 2-DOF vertical arm of docs/law.md section 7.
fn closed_form(q: &[f64], dq: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let (g, m1, m2, l1, l2, jm) = (9.81, 2.0, 1.0, 1.0, 0.8, 0.5);
    let (lc1, lc2, i1, i2) = (l1 / 2.0, l2 / 2.0, m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0);
    let c2 = q[1].cos();
    let m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + jm;
    let m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
    let inertia = DMatrix::from_row_slice(2, 2, &[m11, m12, m12, i2 + m2 * lc2 * lc2 + jm]);
    let hh = m2 * l1 * lc2 * q[1].sin();
    let h = [
        -hh * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]),
        hh * dq[0] * dq[0],
    ];
    let gravity = [
        g * ((m1 * lc1 + m2 * l1) * q[0].cos() + m2 * lc2 * (q[0] + q[1]).cos()),
        g * m2 * lc2 * (q[0] + q[1]).cos(),
    ];
    (
        inertia,
        DVector::from_vec(vec![h[0] + gravity[0], h[1] + gravity[1]]),
    )
}

#[test]
fn planar_arm_matches_the_closed_form_two_link_arm() {
    let arm = PlanarArm::section7();
    for (q, dq) in [
        ([0.3, -0.4], [0.0, 0.0]),
        ([1.1, 2.0], [0.7, -1.3]),
        ([-2.0, 0.5], [3.0, 2.0]),
    ] {
        let (inertia, bias) = closed_form(&q, &dq);
        assert!((arm.inertia(&q) - inertia).norm() < 1e-12);
        let ours = arm.coriolis_centrifugal(&q, &dq) + arm.gravity(&q);
        assert!((ours - bias).norm() < 1e-12, "bias at q = {q:?}");
    }
}

#[test]
fn section7_eigenvalue_bounds_match_the_design_figures() {
    let (lmin, lmax) = bounds::inverse_inertia_eigenvalue_bounds(&PlanarArm::section7(), 2000, 1);
    assert!(
        (lmin - 0.301).abs() < 2e-3 && (lmax - 1.757).abs() < 2e-3,
        "({lmin}, {lmax})"
    );
    let defaults = ftc_law::Parameters::default();
    assert!(defaults.lambda_min_inv_m <= lmin && lmax <= defaults.lambda_max_inv_m);
}

#[test]
fn inverse_dynamics_and_acceleration_agree() {
    let arm = PlanarArm::tapered(7, 3.0, 0.8, 0.45, 0.9, 0.5);
    let q = [0.1, -0.5, 0.9, 0.3, -1.2, 0.4, 2.0];
    let dq = [0.5, -0.2, 0.1, 1.0, -0.7, 0.3, 0.9];
    let ddq = [1.0, 2.0, -1.0, 0.5, 0.0, -3.0, 1.5];
    let tau = arm.inverse_dynamics(1.3, &q, &dq, &ddq);
    let back = arm.acceleration(1.3, &q, &dq, tau.as_slice());
    assert!((back - DVector::from_column_slice(&ddq)).norm() < 1e-9);
    let inertia = arm.inertia(&q);
    assert!((&inertia - inertia.transpose()).norm() < 1e-12);
    assert!(inertia.symmetric_eigenvalues().min() > 0.0);
}

/// Energy: with no gravity, disturbance or torque the arm conserves
/// `q'^T M q' / 2`, which checks H against M.
#[test]
fn coriolis_terms_conserve_kinetic_energy() {
    let mut arm = PlanarArm::tapered(4, 2.0, 0.7, 0.6, 0.9, 0.1);
    arm.gravity = 0.0;
    arm.disturbance = Disturbance::none(4);
    let (mut q, mut dq) = (vec![0.2, -0.3, 0.8, 0.1], vec![1.0, -2.0, 0.5, 1.5]);
    let energy = |q: &[f64], dq: &[f64]| {
        let v = DVector::from_column_slice(dq);
        0.5 * (v.transpose() * arm.inertia(q) * &v)[0]
    };
    let start = energy(&q, &dq);
    for k in 0..200 {
        ftc_sim::integrate(
            &arm,
            k as f64 * 1e-2,
            1e-2,
            10,
            &mut q,
            &mut dq,
            &[0.0; 4],
            &[0.0; 4],
            None,
        );
    }
    let drift = (energy(&q, &dq) - start).abs() / start;
    assert!(drift < 1e-6, "kinetic energy drifted by {drift:e}");
}

fn check_derivatives(reference: &dyn Reference, times: &[f64]) {
    let d = 1e-5;
    for &t in times {
        let (before, now, after) = (
            reference.sample(t - d),
            reference.sample(t),
            reference.sample(t + d),
        );
        for i in 0..reference.dof() {
            let pairs = [
                (&before.q, &after.q, now.qdot[i]),
                (&before.qdot, &after.qdot, now.qddot[i]),
                (&before.qddot, &after.qddot, now.qdddot[i]),
            ];
            for (b, a, derivative) in pairs {
                let numeric = (a[i] - b[i]) / (2.0 * d);
                assert!(
                    (numeric - derivative).abs() < 1e-5 * (1.0 + derivative.abs()),
                    "t = {t}: {numeric} vs {derivative}"
                );
            }
        }
    }
}

#[test]
fn references_have_consistent_derivatives() {
    check_derivatives(&Sinusoids::section7(), &[0.0, 0.7, 3.1]);
    let p2p = PointToPoint {
        start: vec![0.0, 1.0],
        goal: vec![1.0, -1.0],
        t_start: 0.5,
        duration: 2.0,
        profile: Profile::Smooth,
    };
    check_derivatives(&p2p, &[0.2, 0.6, 1.3, 2.4, 3.0]);
    let ends = (p2p.sample(0.5), p2p.sample(2.5));
    assert_eq!(ends.0.q, vec![0.0, 1.0]);
    assert!((ends.1.q[0] - 1.0).abs() < 1e-12 && (ends.1.q[1] + 1.0).abs() < 1e-12);

    let minimum_jerk = PointToPoint {
        profile: Profile::MinimumJerk,
        ..p2p
    };
    check_derivatives(&minimum_jerk, &[0.2, 0.6, 1.3, 2.4, 3.0]);
    let (start, middle, end) = (
        minimum_jerk.sample(0.5 + 1e-9),
        minimum_jerk.sample(1.5),
        minimum_jerk.sample(2.5 - 1e-9),
    );
    assert!(start.qdot[0].abs() < 1e-9 && end.qddot[0].abs() < 1e-6);
    // The minimum-jerk profile's peak speed is 15/8 of the mean speed.
    assert!((middle.qdot[0] - 15.0 / 8.0 / 2.0).abs() < 1e-12);
}

/// A spline through samples of a smooth motion reproduces it and its first
/// two derivatives, and is continuous with consistent derivatives between samples.
#[test]
fn sampled_reference_follows_a_smooth_motion() {
    let truth = Sinusoids::section7();
    let times: Vec<f64> = (0..=600).map(|k| k as f64 * 0.01).collect();
    let values = times.iter().map(|&t| truth.sample(t).q).collect();
    let sampled = Sampled::new(times, values).unwrap();
    for t in [0.5, 1.234, 3.0, 4.567] {
        let (spline, exact) = (sampled.sample(t), truth.sample(t));
        for i in 0..2 {
            assert!((spline.q[i] - exact.q[i]).abs() < 1e-8, "q at {t}");
            assert!((spline.qdot[i] - exact.qdot[i]).abs() < 1e-5, "q' at {t}");
            assert!(
                (spline.qddot[i] - exact.qddot[i]).abs() < 1e-3,
                "q'' at {t}"
            );
        }
    }
    // Inside one interval (the third derivative is constant there).
    check_derivatives(&sampled, &[1.2345, 3.0055]);
    let (end, beyond) = (sampled.sample(6.0), sampled.sample(7.0));
    assert_eq!(end.q, beyond.q);
    assert_eq!(beyond.qdot, vec![0.0, 0.0]);
}

#[test]
fn sampled_reference_refuses_bad_samples() {
    let error = Sampled::new(vec![0.0], vec![vec![1.0]]).unwrap_err();
    assert!(error.contains("at least 2 samples"), "{error}");
    let error = Sampled::new(vec![0.0, 1.0, 1.0], vec![vec![0.0]; 3]).unwrap_err();
    assert!(error.contains("increase strictly: sample 3"), "{error}");
    let error = Sampled::new(vec![0.0, 1.0], vec![vec![0.0, 1.0], vec![0.0]]).unwrap_err();
    assert!(error.contains("sample 2 has 1 joints"), "{error}");
}

#[test]
fn disturbance_derivative_bound_holds() {
    for growth_power in [0.5, 1.0, 2.0] {
        let disturbance = Disturbance {
            growth_power,
            ..Disturbance::section7()
        };
        let (alpha1_0, alpha1_1) = disturbance.derivative_bound(6.0);
        for k in 0..600 {
            let t = k as f64 * 0.01;
            let rate = (disturbance.evaluate(t + 1e-6, &[0.0, 0.0])
                - disturbance.evaluate(t - 1e-6, &[0.0, 0.0]))
                / 2e-6;
            assert!(
                rate.norm() <= alpha1_0 + alpha1_1 * t + 1e-6,
                "p = {growth_power}, t = {t}"
            );
        }
    }
    let (alpha1_0, alpha1_1) = Disturbance::section7().derivative_bound(6.0);
    let defaults = ftc_law::Parameters::default();
    assert!(
        (alpha1_0 - defaults.alpha1_0).abs() < 1e-12
            && (alpha1_1 - defaults.alpha1_1).abs() < 1e-12
    );
}

/// The allocation-free `q''` used in closed loops equals the one composed from
/// `M`, `H`, `G` and `D`, on arms small enough for the stack and beyond.
#[test]
fn allocation_free_acceleration_matches_the_composed_one() {
    use ftc_sim::plant::STACK_DOF;
    for n in [1, 2, 3, 7, STACK_DOF, STACK_DOF + 3] {
        let mut arm = PlanarArm::tapered(n, 3.0, 0.8, 0.45, 0.9, 0.5);
        arm.disturbance.position_coupling = 0.3;
        for k in 0..20 {
            let x = |i: usize, scale: f64| scale * ((i * 7 + k * 13) as f64 * 0.37).sin();
            let q: Vec<f64> = (0..n).map(|i| x(i, 2.5)).collect();
            let qdot: Vec<f64> = (0..n).map(|i| x(i + 3, 1.5)).collect();
            let v: Vec<f64> = (0..n).map(|i| x(i + 5, 20.0)).collect();
            let t = 0.3 * k as f64;
            let composed = arm.acceleration(t, &q, &qdot, &v);
            let mut fast = vec![0.0; n];
            arm.acceleration_into(t, &q, &qdot, &v, &mut fast);
            let difference = (DVector::from_column_slice(&fast) - &composed).norm();
            assert!(
                difference <= 1e-9 * (1.0 + composed.norm()),
                "n = {n}, sample {k}: differ by {difference:e}"
            );
        }
    }
}
