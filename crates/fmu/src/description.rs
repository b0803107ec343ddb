//! modelDescription.xml, generated from the variable table, and read back by the
//! binary at instantiation to learn the number of joints it was packaged for.

use super::variables::{
    variables, Causality, Initial, Location, OutputKind, Variability, MAX_DOF, UNITS,
};
use crate::parameters::{self, Field, Value};
use ftc_dynamics::ChainDefinition;
use ftc_fmi2_export::description::{self, format_real, ModelInfo, Unknown, VariableRow};
pub use ftc_fmi2_export::description::{file_uri_path, path_from_file_uri};
use ftc_law::{Parameter, Parameters};
use quick_xml::events::Event;
use quick_xml::Reader;
use std::path::{Path, PathBuf};

pub const MODEL_NAME: &str = "FiniteTimeController";

/// The description for `n` joints, and its GUID.
pub fn model_description(n: usize) -> (String, String) {
    model_description_for(n, false)
}

/// The description for `n` joints, with or without a nominal model packaged
/// in the resources (which makes `inertia_estimate` start at 2), and its GUID.
pub fn model_description_for(n: usize, packaged_model: bool) -> (String, String) {
    let list = variables(n);
    let defaults = parameters::start_parameters(packaged_model);
    let info = model_info(MODEL_NAME);
    let rows: Vec<VariableRow> = list
        .iter()
        .map(|variable| {
            let start = start_value(variable.location, n, &defaults).map(start_text);
            VariableRow {
                name: &variable.name,
                value_reference: variable.value_reference,
                description: &variable.description,
                causality: Causality::name(variable.causality),
                variability: Variability::name(variable.variability),
                initial: variable.initial.map(Initial::name),
                type_name: variable.scalar_type.fmi2_name(),
                unit: variable.unit,
                start,
                min: None,
                max: None,
            }
        })
        .collect();
    // Indices in the description are 1-based positions in ModelVariables.
    let index_of = |location: Location| {
        list.iter()
            .position(|v| v.location == location)
            .map(|p| p + 1)
    };
    let outputs: Vec<Unknown> = list
        .iter()
        .enumerate()
        .filter(|(_, variable)| variable.causality == Causality::Output)
        .map(|(position, _)| Unknown {
            index: position + 1,
            dependencies: Some(Vec::new()),
        })
        .collect();
    let mut initial_unknowns = Vec::new();
    for (position, variable) in list.iter().enumerate() {
        let Some(depends_on) = initial_dependencies(variable.location) else {
            continue;
        };
        initial_unknowns.push(Unknown {
            index: position + 1,
            dependencies: Some(depends_on.into_iter().filter_map(index_of).collect()),
        });
    }
    description::model_description(&info, &rows, &outputs, &initial_unknowns)
}

/// For a variable the master may read before the first step without having
/// set it (an output, a calculated parameter), what its initial value depends on.
pub(crate) fn initial_dependencies(location: Location) -> Option<Vec<Location>> {
    let eigenvalue_bounds = [
        Field::Law(Parameter::LambdaMinInvM),
        Field::Law(Parameter::LambdaMaxInvM),
    ];
    Some(match location {
        Location::Output(OutputKind::Torque, i) => vec![Location::TorqueStart(i)],
        Location::Output(..) => vec![],
        Location::Mu => eigenvalue_bounds.map(Location::Parameter).to_vec(),
        Location::Rho => [
            Field::Law(Parameter::LambdaMinInvM),
            Field::Law(Parameter::LambdaMaxInvM),
            Field::InertiaEstimate,
            Field::Law(Parameter::RhoModel),
        ]
        .map(Location::Parameter)
        .to_vec(),
        _ => return None,
    })
}

/// A start value as a description writes it.
pub(crate) fn start_text(value: Value) -> String {
    match value {
        Value::Real(x) => format_real(x),
        Value::Integer(i) => i.to_string(),
    }
}

/// What both versions' descriptions say of the FMU, under `name`.
pub(crate) fn model_info(name: &'static str) -> ModelInfo<'static> {
    ModelInfo {
        name,
        description: "Finite-time robust trajectory tracking for a robot manipulator: integral terminal sliding mode with a dynamic computed torque, continuous and chattering-free torque",
        stop_time: 6.0,
        step_size: 0.001,
        can_interpolate_inputs: false,
        max_output_derivative_order: 1,
        units: UNITS,
    }
}

/// Start values come from the defaults of the law and of the instance, so the
/// table never repeats them.
pub(crate) fn start_value(location: Location, n: usize, defaults: &Parameters) -> Option<Value> {
    match location {
        Location::Parameter(field) => Some(parameters::get(defaults, field)),
        Location::TorqueStart(_) | Location::TorqueLimit(_) => Some(Value::Real(0.0)),
        Location::Input(index) => Some(Value::Real(super::instance::default_input(n, index))),
        Location::Output(..) | Location::Mu | Location::Rho => None,
    }
}

/// What the binary learns from the description packaged beside its resources.
#[derive(Debug, Clone, PartialEq)]
pub struct PackagedDescription {
    pub dof: usize,
    pub guid: String,
    /// The nominal model in the resources, and the folder its URDF file is
    /// read from.
    pub nominal_model: Option<(ChainDefinition, PathBuf)>,
}

/// The packaged nominal model's definition, in `resources/`.
pub const NOMINAL_MODEL_FILE: &str = "nominal_model.json";

/// The nominal model packaged in `resources` (its definition, and the folder
/// its URDF file is read from), if the FMU carries one.
pub(crate) fn read_nominal_model(
    resources: &Path,
) -> Result<Option<(ChainDefinition, PathBuf)>, String> {
    let path = resources.join(NOMINAL_MODEL_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let chain: ChainDefinition =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Some((chain, resources.to_path_buf())))
}

/// Reads `modelDescription.xml` next to the resources folder, counts the joints
/// (`q[i]` inputs) and checks the file is exactly what this binary would write
/// for that count.
pub fn read_packaged_description(resource_location: &str) -> Result<PackagedDescription, String> {
    let resources = path_from_file_uri(resource_location)?;
    let root = resources.parent().ok_or_else(|| {
        format!("fmuResourceLocation = '{resource_location}' has no parent folder")
    })?;
    let path = root.join("modelDescription.xml");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "cannot read {}: {e} (the number of joints is read from it)",
            path.display()
        )
    })?;
    let (dof, guid) = scan_description(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if dof == 0 || dof > MAX_DOF {
        return Err(format!(
            "{}: {dof} joints (q[i] inputs); expected 1 to {MAX_DOF}",
            path.display()
        ));
    }
    let nominal_model = read_nominal_model(&resources)?;
    let (expected, expected_guid) = model_description_for(dof, nominal_model.is_some());
    if text != expected {
        return Err(format!(
            "{}: this binary writes another description for {dof} joints (guid {expected_guid}, file has {guid}); repackage the FMU with this binary",
            path.display()
        ));
    }
    Ok(PackagedDescription {
        dof,
        guid,
        nominal_model,
    })
}

fn scan_description(text: &str) -> Result<(usize, String), String> {
    let mut reader = Reader::from_str(text);
    let (mut guid, mut dof) = (None, 0);
    loop {
        match reader
            .read_event()
            .map_err(|e| format!("not well-formed XML: {e}"))?
        {
            Event::Eof => break,
            Event::Start(element) | Event::Empty(element) => {
                let attribute = |name: &str| -> Option<String> {
                    element
                        .try_get_attribute(name)
                        .ok()
                        .flatten()
                        .and_then(|a| a.unescape_value().ok())
                        .map(|v| v.into_owned())
                };
                match element.name().as_ref() {
                    b"fmiModelDescription" => guid = attribute("guid"),
                    b"ScalarVariable" => {
                        let is_position_input = attribute("causality").as_deref() == Some("input")
                            && attribute("name").is_some_and(|name| name.starts_with("q["));
                        dof += usize::from(is_position_input);
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    Ok((dof, guid.ok_or("no guid attribute on fmiModelDescription")?))
}
