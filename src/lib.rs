//! Finite-time robust trajectory tracking for robot manipulators (controller.md),
//! shipped as an FMI 2.0 co-simulation FMU.
//!
//! - [`law`]: the control law, plain safe Rust.
//! - [`sim`]: arm models, references and the closed loop.
#![deny(unsafe_code)]

pub mod law;
pub mod sim;
