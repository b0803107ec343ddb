//! An arm as an FMI 2.0 co-simulation FMU, `ArmPlant`: the partner the
//! controller FMU is coupled with. Inputs: the torque `v[i]` and an external
//! torque `tau_ext[i]`. Outputs: `q[i]`, `qdot[i]` and `qddot[i]`, the last
//! with direct feedthrough from the torques, so a master that reads it after
//! setting the inputs gets the acceleration under the new torque, and one
//! that reads it before gets the one at the end of the step just taken.
//!
//! The arm itself (a planar arm or a URDF chain, its disturbance, the initial
//! state, the RK4 sub-steps) is `resources/arm.json`, a [`PlantPackage`]; the
//! description is made from it, and an instance checks the two agree.

pub mod description;
#[cfg_attr(not(feature = "exports"), allow(dead_code))]
mod instance;
pub mod variables;

pub use variables::PlantPackage;

#[cfg(feature = "exports")]
ftc_fmi2_export::export_fmi2!(abi, crate::instance::ArmInstance);
