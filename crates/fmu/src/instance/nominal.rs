//! The nominal model packaged in the FMU (`inertia_estimate = 2`): `M_hat(q)`
//! and `F_hat(q, q', q'')` from its URDF at every step, allocating nothing
//! after instantiation.

use ftc_dynamics::{crba, inverse_dynamics_rate, ChainDefinition, Data, JointMotion, Model};
use std::path::Path;

pub struct NominalModel {
    model: Model,
    data: Data,
    torque: Vec<f64>,
    f_hat: Vec<f64>,
}

impl NominalModel {
    /// The model `chain` defines, its URDF read from `folder`, for an FMU of
    /// `n` joints.
    pub fn load(chain: &ChainDefinition, folder: &Path, n: usize) -> Result<Self, String> {
        let model = chain
            .load(folder)
            .map_err(|e| format!("the packaged nominal model: {e}"))?;
        if model.joints.len() != n {
            return Err(format!(
                "the packaged nominal model moves {} joints; this FMU has {n}",
                model.joints.len()
            ));
        }
        Ok(NominalModel {
            data: Data::new(&model),
            torque: vec![0.0; n],
            f_hat: vec![0.0; n],
            model,
        })
    }

    /// Evaluates `M_hat` and `F_hat` at one instant.
    pub fn evaluate(&mut self, q: &[f64], qdot: &[f64], qddot: &[f64]) {
        crba(&self.model, &mut self.data, q);
        let motion = JointMotion { q, qdot, qddot };
        inverse_dynamics_rate(
            &self.model,
            &mut self.data,
            motion,
            &mut self.torque,
            &mut self.f_hat,
        );
    }

    /// `M_hat` of the last evaluation, row-major.
    pub fn m_hat(&self) -> &[f64] {
        self.data.mass_matrix()
    }

    pub fn f_hat(&self) -> &[f64] {
        &self.f_hat
    }
}
