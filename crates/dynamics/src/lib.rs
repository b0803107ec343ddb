//! Rigid-body dynamics of fixed-base arms read from URDF, named after the
//! algorithms of Featherstone's "Rigid Body Dynamics Algorithms": the
//! composite rigid body algorithm ([`crba`]) for `M(q)`, the recursive
//! Newton-Euler algorithm ([`rnea`]) for `M q'' + H + G`, forward dynamics, and
//! the rate of the inverse dynamics along the motion
//! ([`inverse_dynamics_rate`]): the `F` of `M q''' + F = v'` that the law's
//! `F_hat` and its bounds `c3, c4, c5` stand for.
//!
//! One [`Model`] per arm, one [`Data`] per evaluator (as Pinocchio pairs them).

mod algorithms;
mod chain;
mod model;
pub mod spatial;
pub mod urdf;

pub use algorithms::{crba, forward_dynamics, inverse_dynamics_rate, rnea, Data, JointMotion};
pub use chain::{ChainDefinition, Payload};
pub use model::{Joint, JointKind, Model, ModelError, STANDARD_GRAVITY};
