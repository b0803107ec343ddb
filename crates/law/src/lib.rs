//! The finite-time robust tracking law of docs/law.md: pure Rust, no FFI, no
//! allocation in [`Controller::step`].

mod controller;
pub mod coupling;
pub mod estimation;
mod last_point;
mod parameters;
mod power;
pub mod response;
mod watch;

pub use controller::{
    all_finite, is_symmetric_positive_definite, norm, Controller, ControllerState, Measurement,
    StepError, StepReport,
};
pub use coupling::{AccelerationTaken, CouplingInForce};
pub use parameters::{
    AccelerationSource, AccelerationTiming, Discretization, Estimation, Exponents, InertiaEstimate,
    JumpEstimate, NominalSource, Parameter, ParameterError, Parameters, Source, TorqueOutput,
};
pub use power::{signed_power, signed_powers, signed_powers_baseline};
pub use watch::{DivergenceWatch, Symptom};
