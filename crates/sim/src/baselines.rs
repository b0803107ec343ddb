//! The controllers this law is compared with, behind the same interface, and the
//! law itself behind that interface. The explicit-sign variant is the law with
//! [`ftc_law::Discretization::Explicit`].

use super::closed_loop::{ControllerError, TorqueSegment, TrackingController};
use ftc_law::{norm, Controller, Measurement};

impl TrackingController for Controller {
    fn dof(&self) -> usize {
        Controller::dof(self)
    }

    fn step(&mut self, m: &Measurement, h: f64) -> Result<TorqueSegment<'_>, ControllerError> {
        Controller::step(self, m, h).map_err(|e| ControllerError(e.to_string()))?;
        let report = self.report();
        Ok(TorqueSegment {
            start: &report.output_start,
            rate: &report.vdot,
            end: self.torque(),
        })
    }

    fn sliding_variable(&self) -> Option<&[f64]> {
        Some(&self.report().s)
    }

    fn robust_gain(&self) -> Option<f64> {
        Some(self.report().kappa)
    }
}

/// `v = mu (q_d'' - kd e' - kp e)`: computed torque with the same scalar inertia
/// `mu` as the law and no model of `H`, `G` or `D`.
#[derive(Debug, Clone)]
pub struct PdComputedTorque {
    pub mu: f64,
    pub kp: f64,
    pub kd: f64,
    torque: Vec<f64>,
    rate: Vec<f64>,
}

impl PdComputedTorque {
    /// Critically damped at `bandwidth` (1/s): `kp = w^2`, `kd = 2 w`.
    pub fn new(n: usize, mu: f64, bandwidth: f64) -> Self {
        PdComputedTorque {
            mu,
            kp: bandwidth * bandwidth,
            kd: 2.0 * bandwidth,
            torque: vec![0.0; n],
            rate: vec![0.0; n],
        }
    }
}

impl TrackingController for PdComputedTorque {
    fn dof(&self) -> usize {
        self.torque.len()
    }

    fn step(&mut self, m: &Measurement, _h: f64) -> Result<TorqueSegment<'_>, ControllerError> {
        for i in 0..self.torque.len() {
            let e = m.q[i] - m.q_d[i];
            let e_dot = m.qdot[i] - m.q_d_dot[i];
            self.torque[i] = self.mu * (m.q_d_ddot[i] - self.kd * e_dot - self.kp * e);
        }
        Ok(TorqueSegment {
            start: &self.torque,
            rate: &self.rate,
            end: &self.torque,
        })
    }
}

/// First-order sliding mode on `sigma = e' + lambda e` with the unit vector
/// replaced by a saturation of width `phi`: a continuous torque, but only
/// ultimately bounded error. Sampled at `h`, the layer's slope
/// `lambda_max_invM mu gain / width` must stay below `1 / h`, so the width
/// used is at least `h lambda_max_invM mu gain`. Its gain comes from bounds of the same kind as the
/// law's: `||H + G + D|| <= c1 ||q'||^2 + c2 + alpha0_0 + alpha0_1 t`.
#[derive(Debug, Clone)]
pub struct BoundaryLayerSlidingMode {
    pub mu: f64,
    pub rho: f64,
    pub lambda_max_inv_m: f64,
    pub lambda: f64,
    pub phi: f64,
    pub c1: f64,
    pub c2: f64,
    pub alpha0_0: f64,
    pub alpha0_1: f64,
    pub eta: f64,
    nominal: Vec<f64>,
    torque: Vec<f64>,
    rate: Vec<f64>,
}

impl BoundaryLayerSlidingMode {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        lambda_min_inv_m: f64,
        lambda_max_inv_m: f64,
        lambda: f64,
        phi: f64,
        c1: f64,
        c2: f64,
        alpha0: (f64, f64),
    ) -> Self {
        BoundaryLayerSlidingMode {
            mu: 2.0 / (lambda_min_inv_m + lambda_max_inv_m),
            rho: (lambda_max_inv_m - lambda_min_inv_m) / (lambda_max_inv_m + lambda_min_inv_m),
            lambda_max_inv_m,
            lambda,
            phi,
            c1,
            c2,
            alpha0_0: alpha0.0,
            alpha0_1: alpha0.1,
            eta: 1.0,
            nominal: vec![0.0; n],
            torque: vec![0.0; n],
            rate: vec![0.0; n],
        }
    }
}

impl TrackingController for BoundaryLayerSlidingMode {
    fn dof(&self) -> usize {
        self.torque.len()
    }

    fn step(&mut self, m: &Measurement, h: f64) -> Result<TorqueSegment<'_>, ControllerError> {
        let n = self.torque.len();
        for i in 0..n {
            let e_dot = m.qdot[i] - m.q_d_dot[i];
            self.nominal[i] = m.q_d_ddot[i] - self.lambda * e_dot;
        }
        let speed = norm(m.qdot);
        let force_bound = self.c1 * speed * speed + self.c2 + self.alpha0_0 + self.alpha0_1 * m.t;
        let gain =
            (self.rho * norm(&self.nominal) + self.lambda_max_inv_m * force_bound + self.eta)
                / (1.0 - self.rho);
        let width = self.phi.max(h * self.lambda_max_inv_m * self.mu * gain);
        for i in 0..n {
            let e = m.q[i] - m.q_d[i];
            let sigma = (m.qdot[i] - m.q_d_dot[i]) + self.lambda * e;
            let saturated = (sigma / width).clamp(-1.0, 1.0);
            self.torque[i] = self.mu * (self.nominal[i] - gain * saturated);
        }
        Ok(TorqueSegment {
            start: &self.torque,
            rate: &self.rate,
            end: &self.torque,
        })
    }
}
