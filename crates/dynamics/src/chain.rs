//! A serial chain of a URDF file as data: what a scenario file, an arm FMU
//! and a controller FMU with a packaged nominal model carry, and the
//! [`Model`] it gives.

use crate::model::{Model, ModelError};
use crate::spatial::Inertia;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The controlled joints of a URDF file, the others locked, gravity, and
/// the bodies' mass scales.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainDefinition {
    /// The URDF file, relative to the folder the definition is read from.
    pub file: String,
    /// The controlled joints, from the base out.
    pub joints: Vec<String>,
    /// The other joints, held at these values (0 for any not named).
    pub locked: BTreeMap<String, f64>,
    /// m/s^2, the base's z axis pointing up.
    pub gravity: f64,
    /// Body `i`'s mass and inertias multiplied by `mass_scales[i]`
    /// (empty: the file's values).
    pub mass_scales: Vec<f64>,
    /// A point mass carried by the last body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<Payload>,
}

/// A point mass fixed to the last controlled body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Payload {
    /// kg
    pub mass: f64,
    /// m, in the frame of the last controlled joint.
    pub at: [f64; 3],
}

impl ChainDefinition {
    /// The model, its URDF file read from `folder`. Every refusal names the
    /// file.
    pub fn load(&self, folder: &Path) -> Result<Model, ModelError> {
        let path = folder.join(&self.file);
        let in_file = |e: ModelError| ModelError(format!("{}: {e}", path.display()));
        let robot = crate::urdf::read_file(&path)
            .map_err(|e| ModelError(format!("{}: {e}", path.display())))?;
        let mut model = Model::from_urdf(&robot, &self.joints, &self.locked).map_err(in_file)?;
        model.set_gravity([0.0, 0.0, -self.gravity]);
        if !self.mass_scales.is_empty() {
            model = model.with_mass_scales(&self.mass_scales).map_err(in_file)?;
        }
        match self.payload {
            Some(payload) => model.with_payload(payload).map_err(in_file),
            None => Ok(model),
        }
    }
}

impl Model {
    /// This model with `payload` added to its last body.
    pub fn with_payload(&self, payload: Payload) -> Result<Model, ModelError> {
        if !(payload.mass.is_finite()
            && payload.mass >= 0.0
            && payload.at.iter().all(|x| x.is_finite()))
        {
            return Err(ModelError(format!(
                "payload of {} kg at {:?} m: expected a finite mass >= 0 at a finite point",
                payload.mass, payload.at
            )));
        }
        let mut model = self.clone();
        if let Some(last) = model.joints.last_mut() {
            last.inertia +=
                Inertia::from_center(payload.mass, Vector3::from(payload.at), Matrix3::zeros());
        }
        Ok(model)
    }

    /// This model with body `i`'s mass and inertia (its link and those
    /// locked to it) multiplied by `scales[i]`.
    pub fn with_mass_scales(&self, scales: &[f64]) -> Result<Model, ModelError> {
        if scales.len() != self.joints.len() {
            return Err(ModelError(format!(
                "{} mass scales for {} bodies",
                scales.len(),
                self.joints.len()
            )));
        }
        if let Some((i, scale)) = scales
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s > 0.0))
        {
            return Err(ModelError(format!(
                "mass scale {scale} of body {} ({}): expected a finite number > 0",
                i + 1,
                self.joints[i].name
            )));
        }
        let mut model = self.clone();
        for (joint, &scale) in model.joints.iter_mut().zip(scales) {
            joint.inertia = joint.inertia.scaled(scale);
        }
        Ok(model)
    }
}
