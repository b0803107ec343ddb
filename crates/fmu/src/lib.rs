//! The controller as an FMI 2.0 co-simulation FMU: the variable table, the model
//! description made from it, the instance (its values, the law's steps, its
//! FMU state) and the state format. The state machine and the C functions are
//! the common glue's (`ftc-fmi2-export`). Built as the FMU's shared library;
//! the packaging crate reads the variable table and the description.

//! Public for its users: the variable table, the description and the
//! parameters (the packaging and the tool read them), the exported C functions,
//! and the FMU state format and state names (conformance tests put an instance
//! in any state by restoring a relabelled serialized state).

pub mod description;
mod instance;
pub mod parameters;
pub mod state;
pub mod variables;

pub use ftc_fmi2_export::{Category, MachineState, Status};

ftc_fmi2_export::export_fmi2!(abi, crate::instance::Instance);
