//! A joint trajectory as an FMI 2.0 co-simulation FMU, `JointTrajectory`: the
//! signal source that closes a system of the controller and an arm FMU in any
//! master. Outputs `q_d[i]`, `q_d_dot[i]`, `q_d_ddot[i]` and `q_d_dddot[i]` at
//! the FMU's time, under the names of the controller's inputs; no inputs.
//!
//! The trajectory (sines, a point-to-point profile or a spline through
//! samples) is `resources/trajectory.json`, an [`ftc_sim::reference::Trajectory`].

pub mod description;
#[cfg_attr(not(feature = "exports"), allow(dead_code))]
mod instance;

pub use description::{model_description, Output, MODEL_NAME, TRAJECTORY_FILE};

#[cfg(feature = "exports")]
ftc_fmi2_export::export_fmi2!(abi, crate::instance::TrajectoryInstance);
