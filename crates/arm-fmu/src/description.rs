//! The arm FMU's modelDescription.xml, made from its package.

use crate::variables::{Block, PlantPackage, Variable, MAX_SUBSTEPS, MODEL_NAME};
use ftc_fmi2_export::description::{self, format_real, ModelInfo, Unknown, VariableRow};

const UNITS: &[(&str, [i32; 4])] = &[
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("N.m", [1, 2, -2, 0]),
];

/// The description of the arm FMU made from `package`, and its GUID.
pub fn model_description(package: &PlantPackage) -> (String, String) {
    let n = package.q_start.len();
    let all = Variable::all(n);
    let names: Vec<String> = all.iter().map(|v| v.name()).collect();
    let rows: Vec<VariableRow> = all
        .iter()
        .zip(&names)
        .map(|(&variable, name)| row(variable, name, package))
        .collect();
    // Indices are 1-based positions in ModelVariables, which is in reference order.
    let index = |variable: Variable| variable.reference(n) as usize + 1;
    let torques: Vec<usize> = [Block::Torque, Block::ExternalTorque]
        .into_iter()
        .flat_map(|block| (0..n).map(move |i| index(Variable::Element(block, i))))
        .collect();
    // q and q' depend on no input, q'' on every torque; at the start, q and q'
    // are their start values.
    let (mut outputs, mut initial_unknowns) = (Vec::new(), Vec::new());
    for block in [Block::Position, Block::Velocity, Block::Acceleration] {
        for i in 0..n {
            let (direct, initial) = match block {
                Block::Position => (
                    vec![],
                    Some(vec![index(Variable::Element(Block::PositionStart, i))]),
                ),
                Block::Velocity => (
                    vec![],
                    Some(vec![index(Variable::Element(Block::VelocityStart, i))]),
                ),
                _ => (torques.clone(), None),
            };
            let output = index(Variable::Element(block, i));
            outputs.push(Unknown {
                index: output,
                dependencies: Some(direct),
            });
            initial_unknowns.push(Unknown {
                index: output,
                dependencies: initial,
            });
        }
    }
    let info = ModelInfo {
        name: MODEL_NAME,
        description: "A robot arm: joint torques in, joint positions, velocities and accelerations out (RK4 inside the step)",
        stop_time: 6.0,
        step_size: 0.001,
        can_interpolate_inputs: true,
        max_output_derivative_order: 0,
        units: UNITS,
    };
    description::model_description(&info, &rows, &outputs, &initial_unknowns)
}

fn row<'a>(variable: Variable, name: &'a str, package: &PlantPackage) -> VariableRow<'a> {
    let n = package.q_start.len();
    let value_reference = variable.reference(n);
    match variable {
        Variable::Element(block, i) => {
            let start = match block {
                Block::Torque | Block::ExternalTorque => Some(0.0),
                Block::PositionStart => Some(package.q_start[i]),
                Block::VelocityStart => Some(package.qdot_start[i]),
                _ => None,
            };
            let (causality, variability, initial) = if block.is_input() {
                ("input", "continuous", None)
            } else if block.is_output() {
                ("output", "continuous", Some("calculated"))
            } else {
                ("parameter", "fixed", Some("exact"))
            };
            VariableRow {
                name,
                value_reference,
                description: block.description(),
                causality,
                variability,
                initial,
                type_name: "Real",
                unit: Some(block.unit()),
                start: start.map(format_real),
                min: None,
                max: None,
            }
        }
        Variable::Substeps => VariableRow {
            name,
            value_reference,
            description: "RK4 steps per communication step",
            causality: "parameter",
            variability: "fixed",
            initial: Some("exact"),
            type_name: "Integer",
            unit: None,
            start: Some(package.substeps.to_string()),
            min: Some("1".into()),
            max: Some(MAX_SUBSTEPS.to_string()),
        },
        Variable::DisturbanceGain => VariableRow {
            name,
            value_reference,
            description: "factor on the packaged arm's disturbance (0 turns it off)",
            causality: "parameter",
            variability: "fixed",
            initial: Some("exact"),
            type_name: "Real",
            unit: None,
            start: Some(format_real(1.0)),
            min: None,
            max: None,
        },
    }
}
