//! An arm as data: what a plant FMU carries in its resources and builds its
//! dynamics from.

use super::plant::{Disturbance, PlanarArm, Plant};
use super::urdf::UrdfArm;
use ftc_dynamics::ChainDefinition;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A planar arm given link by link, or a serial chain of a URDF file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ArmDefinition {
    Planar(PlanarArm),
    Urdf {
        #[serde(flatten)]
        chain: ChainDefinition,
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
            ArmDefinition::Urdf { chain, disturbance } => {
                let model = chain.load(folder).map_err(|e| e.to_string())?;
                let arm = UrdfArm::new(model, disturbance.clone());
                if disturbance.amplitudes.len() != arm.dof() {
                    return Err(format!(
                        "the disturbance has {} amplitudes for {} joints",
                        disturbance.amplitudes.len(),
                        arm.dof()
                    ));
                }
                Ok(Box::new(arm))
            }
        }
    }
}
