//! The variable table of the arm FMU, and the package it is made from.

use ftc_sim::arm::ArmDefinition;
use serde::{Deserialize, Serialize};

pub const MODEL_NAME: &str = "ArmPlant";

/// Where the arm's definition lies inside the FMU's resources folder.
pub const PACKAGE_FILE: &str = "arm.json";

/// Everything an arm FMU is made from: the arm and the start values of its
/// parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantPackage {
    pub arm: ArmDefinition,
    pub q_start: Vec<f64>,
    pub qdot_start: Vec<f64>,
    /// RK4 steps per communication step.
    pub substeps: usize,
}

/// The largest number of RK4 sub-steps per communication step.
pub const MAX_SUBSTEPS: i32 = 10_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Block {
    /// `v[i]`, input, N m.
    Torque,
    /// `tau_ext[i]`, input, N m: added to `v`.
    ExternalTorque,
    Position,
    Velocity,
    Acceleration,
    /// `q_start[i]`, parameter.
    PositionStart,
    /// `qdot_start[i]`, parameter.
    VelocityStart,
}

impl Block {
    pub const ALL: [Block; 7] = [
        Block::Torque,
        Block::ExternalTorque,
        Block::Position,
        Block::Velocity,
        Block::Acceleration,
        Block::PositionStart,
        Block::VelocityStart,
    ];

    pub fn base_name(self) -> &'static str {
        match self {
            Block::Torque => "v",
            Block::ExternalTorque => "tau_ext",
            Block::Position => "q",
            Block::Velocity => "qdot",
            Block::Acceleration => "qddot",
            Block::PositionStart => "q_start",
            Block::VelocityStart => "qdot_start",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Block::Torque | Block::ExternalTorque => "N.m",
            Block::Position | Block::PositionStart => "rad",
            Block::Velocity | Block::VelocityStart => "rad/s",
            Block::Acceleration => "rad/s2",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Block::Torque => "joint torque, held over the step",
            Block::ExternalTorque => "external joint torque added to v, held over the step",
            Block::Position => "joint position",
            Block::Velocity => "joint velocity",
            Block::Acceleration => {
                "joint acceleration under the torques set now (direct feedthrough)"
            }
            Block::PositionStart => "joint position at the start",
            Block::VelocityStart => "joint velocity at the start",
        }
    }

    pub fn is_input(self) -> bool {
        matches!(self, Block::Torque | Block::ExternalTorque)
    }

    pub fn is_output(self) -> bool {
        matches!(
            self,
            Block::Position | Block::Velocity | Block::Acceleration
        )
    }

    /// The value reference of element `i` (0-based) for `n` joints.
    pub fn reference(self, n: usize, i: usize) -> u32 {
        (self as usize * n + i) as u32
    }
}

/// What a value reference of an `n`-joint arm FMU refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variable {
    Element(Block, usize),
    Substeps,
    DisturbanceGain,
}

impl Variable {
    pub fn of_reference(n: usize, value_reference: u32) -> Option<Variable> {
        let r = value_reference as usize;
        let blocks = Block::ALL.len() * n;
        match r {
            _ if r < blocks => Some(Variable::Element(Block::ALL[r / n], r % n)),
            _ if r == blocks => Some(Variable::Substeps),
            _ if r == blocks + 1 => Some(Variable::DisturbanceGain),
            _ => None,
        }
    }

    pub fn reference(self, n: usize) -> u32 {
        match self {
            Variable::Element(block, i) => block.reference(n, i),
            Variable::Substeps => (Block::ALL.len() * n) as u32,
            Variable::DisturbanceGain => (Block::ALL.len() * n + 1) as u32,
        }
    }

    pub fn name(self) -> String {
        match self {
            Variable::Element(block, i) => format!("{}[{}]", block.base_name(), i + 1),
            Variable::Substeps => "substeps".into(),
            Variable::DisturbanceGain => "disturbance_gain".into(),
        }
    }

    /// Every variable, in value-reference order.
    pub fn all(n: usize) -> Vec<Variable> {
        Block::ALL
            .into_iter()
            .flat_map(|block| (0..n).map(move |i| Variable::Element(block, i)))
            .chain([Variable::Substeps, Variable::DisturbanceGain])
            .collect()
    }
}
