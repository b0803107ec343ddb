//! An arm as data: what a plant FMU carries in its resources and builds its
//! dynamics from.

use super::plant::{Disturbance, PlanarArm, Plant};
use super::urdf::UrdfArm;
use ftc_dynamics::Model;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// A planar arm given link by link, or a serial chain of a URDF file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ArmDefinition {
    Planar(PlanarArm),
    Urdf {
        /// The URDF file, relative to the folder the definition is read from.
        file: String,
        /// The controlled joints, from the base out.
        joints: Vec<String>,
        /// The other joints, held at these values (0 for any not named).
        locked: BTreeMap<String, f64>,
        /// m/s^2, the base's z axis pointing up.
        gravity: f64,
        /// Body `i`'s mass and inertias multiplied by `mass_scales[i]`
        /// (empty: the file's values).
        mass_scales: Vec<f64>,
        disturbance: Disturbance,
    },
}

impl ArmDefinition {
    pub fn disturbance(&self) -> &Disturbance {
        match self {
            ArmDefinition::Planar(arm) => &arm.disturbance,
            ArmDefinition::Urdf { disturbance, .. } => disturbance,
        }
    }

    /// The same arm with its disturbance multiplied by `gain`.
    pub fn with_disturbance_gain(&self, gain: f64) -> ArmDefinition {
        let mut scaled = self.clone();
        let disturbance = match &mut scaled {
            ArmDefinition::Planar(arm) => &mut arm.disturbance,
            ArmDefinition::Urdf { disturbance, .. } => disturbance,
        };
        disturbance.amplitudes.iter_mut().for_each(|a| *a *= gain);
        disturbance.position_coupling *= gain;
        scaled
    }

    /// The arm's dynamics; a URDF file is read from `folder`.
    pub fn build(&self, folder: &Path) -> Result<Box<dyn Plant>, String> {
        match self {
            ArmDefinition::Planar(arm) => Ok(Box::new(arm.clone())),
            ArmDefinition::Urdf {
                file,
                joints,
                locked,
                gravity,
                mass_scales,
                disturbance,
            } => {
                let mut model = Model::from_urdf_file(&folder.join(file), joints, locked)
                    .map_err(|e| e.to_string())?;
                model.set_gravity([0.0, 0.0, -gravity]);
                let arm = UrdfArm::new(model, disturbance.clone());
                if disturbance.amplitudes.len() != arm.dof() {
                    return Err(format!(
                        "the disturbance has {} amplitudes for {} joints",
                        disturbance.amplitudes.len(),
                        arm.dof()
                    ));
                }
                Ok(Box::new(if mass_scales.is_empty() {
                    arm
                } else {
                    if mass_scales.len() != arm.dof() {
                        return Err(format!(
                            "{} mass scales for {} bodies",
                            mass_scales.len(),
                            arm.dof()
                        ));
                    }
                    arm.with_mass_scales(mass_scales)
                }))
            }
        }
    }
}
