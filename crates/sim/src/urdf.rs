//! An arm read from its URDF as a [`Plant`]: the dynamics of `ftc-dynamics`
//! behind the interface the closed loop and the bounds sampling use.

use super::plant::{Disturbance, Plant};
use ftc_dynamics::{crba, forward_dynamics, rnea, Data, JointMotion, Model};
use nalgebra::{DMatrix, DVector};
use std::cell::RefCell;

/// A URDF arm with a disturbance acting on its joints.
#[derive(Debug, Clone)]
pub struct UrdfArm {
    pub model: Model,
    pub disturbance: Disturbance,
    /// The algorithms' workspace and a torque buffer; a `Plant` is
    /// evaluated through `&self`.
    data: RefCell<Data>,
    torque: RefCell<Vec<f64>>,
}

impl UrdfArm {
    pub fn new(model: Model, disturbance: Disturbance) -> Self {
        let data = RefCell::new(Data::new(&model));
        let torque = RefCell::new(vec![0.0; model.joints.len()]);
        UrdfArm {
            model,
            disturbance,
            data,
            torque,
        }
    }

    /// A nominal model of this arm: body `i`'s mass and inertia (its link and
    /// those locked to it) multiplied by `scales[i]`.
    pub fn with_mass_scales(&self, scales: &[f64]) -> UrdfArm {
        let model = self
            .model
            .with_mass_scales(scales)
            .expect("one positive scale per body");
        UrdfArm::new(model, self.disturbance.clone())
    }

    fn torques(&self, q: &[f64], qdot: &[f64], qddot: &[f64]) -> DVector<f64> {
        let mut tau = DVector::zeros(self.dof());
        let motion = JointMotion { q, qdot, qddot };
        rnea(
            &self.model,
            &mut self.data.borrow_mut(),
            motion,
            tau.as_mut_slice(),
        );
        tau
    }
}

impl Plant for UrdfArm {
    fn dof(&self) -> usize {
        self.model.joints.len()
    }

    fn inertia(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.dof();
        let mut data = self.data.borrow_mut();
        crba(&self.model, &mut data, q);
        DMatrix::from_row_slice(n, n, data.mass_matrix())
    }

    fn coriolis_centrifugal(&self, q: &[f64], qdot: &[f64]) -> DVector<f64> {
        let zeros = vec![0.0; self.dof()];
        self.torques(q, qdot, &zeros) - self.torques(q, &zeros, &zeros)
    }

    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        let zeros = vec![0.0; self.dof()];
        self.torques(q, &zeros, &zeros)
    }

    fn disturbance(&self, t: f64, q: &[f64], _qdot: &[f64]) -> DVector<f64> {
        self.disturbance.evaluate(t, q)
    }

    fn disturbance_law(&self) -> &Disturbance {
        &self.disturbance
    }

    /// The URDF's limits; a joint without them turns through a full circle.
    fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.model
            .joints
            .iter()
            .map(|joint| {
                let (lower, upper) = (joint.lower, joint.upper);
                if lower.is_finite() && upper.is_finite() && lower < upper {
                    (lower, upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                }
            })
            .collect()
    }

    /// `M^-1 (v - H - G - D)` by forward dynamics, allocating nothing.
    fn acceleration_into(&self, t: f64, q: &[f64], qdot: &[f64], v: &[f64], out: &mut [f64]) {
        let mut torque = self.torque.borrow_mut();
        self.disturbance.evaluate_into(t, q, &mut torque);
        for (tau, v) in torque.iter_mut().zip(v) {
            *tau = v - *tau;
        }
        if !forward_dynamics(
            &self.model,
            &mut self.data.borrow_mut(),
            q,
            qdot,
            &torque,
            out,
        ) {
            out.fill(f64::NAN);
        }
    }
}
