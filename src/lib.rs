//! The command-line tool around the controller FMU: package it, simulate a
//! scenario through it, compare it with baselines, sample an arm's bounds.
//!
//! - [`cli`]: the commands; [`scenario`]: scenario files.
//! - [`fmu_controller`]: the packaged FMU behind the closed loop's controller interface.
//! - [`compare`], [`demo`], [`report`]: runs, tables, files and plots.
//! - [`worker`]: a campaign's runs, one process for many.
#![deny(unsafe_code)]

pub mod cli;
pub mod compare;
pub mod cosimulation;
pub mod demo;
pub mod fmu_controller;
pub mod report;
pub mod scenario;
pub mod worker;
