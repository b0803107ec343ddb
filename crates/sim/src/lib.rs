//! Plants, references and the closed loop that tests, benchmarks and the demo
//! run the controller in.

pub mod arm;
pub mod baselines;
pub mod bounds;
mod closed_loop;
pub mod plant;
pub mod reference;
pub mod urdf;

pub use closed_loop::{
    integrate, simulate, simulate_observed, simulate_with_model, ControllerError, Hold,
    MeasurementNoise, Sample, SimConfig, StepSchedule, Summary, TorqueSegment, Trace,
    TrackingController, SETTLING_THRESHOLDS,
};
