//! Finite-time robust trajectory tracking for robot manipulators (controller.md),
//! shipped as an FMI 2.0 co-simulation FMU.
//!
//! - [`law`]: the control law, plain safe Rust.
//! - [`fmu`]: the FMU around it: variable table, description, instance, C ABI.
//! - [`package`]: writes the `.fmu`.
//! - [`master`]: loads and co-simulates FMI 2.0 FMUs.
//! - [`sim`]: arm models, references, the closed loop and baselines.
//! - [`report`], [`demo`]: the main job's tables, files and plots.
#![deny(unsafe_code)]

pub mod cli;
pub mod compare;
pub mod demo;
pub mod differentiator;
pub mod fmi2;
pub mod fmu;
pub mod law;
pub mod master;
pub mod package;
pub mod report;
pub mod scenario;
pub mod sim;
