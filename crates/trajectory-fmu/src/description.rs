//! The trajectory FMU's variables and its modelDescription.xml.

use ftc_fmi2_export::description::{self, ModelInfo, Unknown, VariableRow};

pub const MODEL_NAME: &str = "JointTrajectory";

/// Where the trajectory lies inside the FMU's resources folder.
pub const TRAJECTORY_FILE: &str = "trajectory.json";

/// The four output blocks, `n` elements each, in value-reference order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    Position,
    Velocity,
    Acceleration,
    Jerk,
}

impl Output {
    pub const ALL: [Output; 4] = [
        Output::Position,
        Output::Velocity,
        Output::Acceleration,
        Output::Jerk,
    ];

    pub fn base_name(self) -> &'static str {
        match self {
            Output::Position => "q_d",
            Output::Velocity => "q_d_dot",
            Output::Acceleration => "q_d_ddot",
            Output::Jerk => "q_d_dddot",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Output::Position => "rad",
            Output::Velocity => "rad/s",
            Output::Acceleration => "rad/s2",
            Output::Jerk => "rad/s3",
        }
    }

    fn description(self) -> &'static str {
        match self {
            Output::Position => "desired joint position",
            Output::Velocity => "desired joint velocity",
            Output::Acceleration => "desired joint acceleration",
            Output::Jerk => "desired joint jerk",
        }
    }

    /// The output block and element (0-based) of a value reference, for `n` joints.
    pub fn of_reference(n: usize, value_reference: u32) -> Option<(Output, usize)> {
        let r = value_reference as usize;
        Output::ALL.get(r / n).map(|&block| (block, r % n))
    }

    pub fn name(self, i: usize) -> String {
        format!("{}[{}]", self.base_name(), i + 1)
    }
}

const UNITS: &[(&str, [i32; 4])] = &[
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("rad/s3", [0, 0, -3, 1]),
];

/// The description of an `n`-joint trajectory FMU, and its GUID.
pub fn model_description(n: usize) -> (String, String) {
    let names: Vec<(Output, usize, String)> = Output::ALL
        .into_iter()
        .flat_map(|block| (0..n).map(move |i| (block, i, block.name(i))))
        .collect();
    let rows: Vec<VariableRow> = names
        .iter()
        .enumerate()
        .map(|(reference, (block, _, name))| VariableRow {
            name,
            value_reference: reference as u32,
            description: block.description(),
            causality: "output",
            variability: "continuous",
            initial: Some("calculated"),
            type_name: "Real",
            unit: Some(block.unit()),
            start: None,
            min: None,
            max: None,
        })
        .collect();
    // Functions of time alone: no output depends on an input.
    let outputs: Vec<Unknown> = (1..=rows.len())
        .map(|index| Unknown {
            index,
            dependencies: Some(vec![]),
        })
        .collect();
    let info = ModelInfo {
        name: MODEL_NAME,
        description: "A desired joint trajectory q_d(t) with its first three derivatives",
        stop_time: 6.0,
        step_size: 0.001,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        units: UNITS,
    };
    description::model_description(&info, &rows, &outputs, &outputs)
}
