//! modelDescription.xml, generated from the variable table, and read back by the
//! binary at instantiation to learn the number of joints it was packaged for.

use super::variables::{
    variables, Causality, Initial, Location, OutputKind, ScalarType, Variability, Variable,
    MAX_DOF, UNITS,
};
use super::Category;
use crate::parameters::{self, Field, Value};
use ftc_fmi2_export::digest::with_guid;
use ftc_law::{Parameter, Parameters};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::{Reader, Writer};
use std::path::PathBuf;

pub const MODEL_NAME: &str = "FiniteTimeController";

/// The description for `n` joints, and its GUID.
pub fn model_description(n: usize) -> (String, String) {
    let placeholder = "{GUID}";
    with_guid(&render(n, placeholder), placeholder)
}

/// Start values come from the defaults of the law and of the instance, so the
/// table never repeats them.
fn start_value(variable: &Variable, n: usize, defaults: &Parameters) -> Option<Value> {
    match variable.location {
        Location::Parameter(field) => Some(parameters::get(defaults, field)),
        Location::TorqueStart(_) | Location::TorqueLimit(_) => Some(Value::Real(0.0)),
        Location::Input(index) => Some(Value::Real(super::instance::default_input(n, index))),
        Location::Output(..) | Location::Mu | Location::Rho => None,
    }
}

fn format_real(x: f64) -> String {
    // Rust's shortest round-trip form, which every XML double parser reads back exactly.
    format!("{x:?}")
}

fn render(n: usize, guid: &str) -> String {
    let list = variables(n);
    let defaults = Parameters::default();
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let write =
        |w: &mut Writer<Vec<u8>>, event: Event| w.write_event(event).expect("writing to memory");
    write(
        &mut w,
        Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)),
    );
    let generation_tool = format!("finite-time-controller {}", env!("CARGO_PKG_VERSION"));
    let root = BytesStart::new("fmiModelDescription").with_attributes([
        ("fmiVersion", "2.0"),
        ("modelName", MODEL_NAME),
        ("guid", guid),
        ("description", "Finite-time robust trajectory tracking for a robot manipulator: integral terminal sliding mode with a dynamic computed torque, continuous and chattering-free torque"),
        ("version", env!("CARGO_PKG_VERSION")),
        ("generationTool", generation_tool.as_str()),
        ("variableNamingConvention", "structured"),
        ("numberOfEventIndicators", "0"),
    ]);
    write(&mut w, Event::Start(root));
    write(
        &mut w,
        Event::Empty(BytesStart::new("CoSimulation").with_attributes([
            ("modelIdentifier", MODEL_NAME),
            ("needsExecutionTool", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canInterpolateInputs", "false"),
            ("maxOutputDerivativeOrder", "1"),
            ("canRunAsynchronuously", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "true"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ])),
    );

    write(&mut w, Event::Start(BytesStart::new("UnitDefinitions")));
    for (name, [kg, m, s, rad]) in UNITS {
        write(
            &mut w,
            Event::Start(BytesStart::new("Unit").with_attributes([("name", *name)])),
        );
        let exponents: Vec<(&str, String)> = [("kg", kg), ("m", m), ("s", s), ("rad", rad)]
            .into_iter()
            .filter(|(_, e)| **e != 0)
            .map(|(base, e)| (base, e.to_string()))
            .collect();
        write(
            &mut w,
            Event::Empty(
                BytesStart::new("BaseUnit")
                    .with_attributes(exponents.iter().map(|(k, v)| (*k, v.as_str()))),
            ),
        );
        write(&mut w, Event::End(BytesEnd::new("Unit")));
    }
    write(&mut w, Event::End(BytesEnd::new("UnitDefinitions")));

    write(&mut w, Event::Start(BytesStart::new("LogCategories")));
    for category in Category::ALL {
        write(
            &mut w,
            Event::Empty(BytesStart::new("Category").with_attributes([
                ("name", category.name()),
                ("description", category.description()),
            ])),
        );
    }
    write(&mut w, Event::End(BytesEnd::new("LogCategories")));

    write(
        &mut w,
        Event::Empty(BytesStart::new("DefaultExperiment").with_attributes([
            ("startTime", "0"),
            ("stopTime", "6"),
            ("stepSize", "0.001"),
        ])),
    );

    write(&mut w, Event::Start(BytesStart::new("ModelVariables")));
    for variable in &list {
        let value_reference = variable.value_reference.to_string();
        let mut element = BytesStart::new("ScalarVariable").with_attributes([
            ("name", variable.name.as_str()),
            ("valueReference", value_reference.as_str()),
            ("description", variable.description.as_str()),
            ("causality", Causality::name(variable.causality)),
            ("variability", Variability::name(variable.variability)),
        ]);
        if let Some(initial) = variable.initial {
            element.push_attribute((
                "initial",
                if initial == Initial::Exact {
                    "exact"
                } else {
                    "calculated"
                },
            ));
        }
        write(&mut w, Event::Start(element));
        let (tag, start) = match (variable.scalar_type, start_value(variable, n, &defaults)) {
            (ScalarType::Real, Some(Value::Real(x))) => ("Real", Some(format_real(x))),
            (ScalarType::Integer, Some(Value::Integer(i))) => ("Integer", Some(i.to_string())),
            (ScalarType::Real, _) => ("Real", None),
            (ScalarType::Integer, _) => ("Integer", None),
        };
        let mut value = BytesStart::new(tag);
        if let Some(unit) = variable.unit {
            value.push_attribute(("unit", unit));
        }
        if let Some(start) = &start {
            value.push_attribute(("start", start.as_str()));
        }
        write(&mut w, Event::Empty(value));
        write(&mut w, Event::End(BytesEnd::new("ScalarVariable")));
    }
    write(&mut w, Event::End(BytesEnd::new("ModelVariables")));

    // Indices in the description are 1-based positions in ModelVariables.
    let index_of = |location: Location| {
        list.iter()
            .position(|v| v.location == location)
            .map(|p| (p + 1).to_string())
    };
    write(&mut w, Event::Start(BytesStart::new("ModelStructure")));
    write(&mut w, Event::Start(BytesStart::new("Outputs")));
    for (position, variable) in list.iter().enumerate() {
        if variable.causality == Causality::Output {
            let index = (position + 1).to_string();
            write(
                &mut w,
                Event::Empty(
                    BytesStart::new("Unknown")
                        .with_attributes([("index", index.as_str()), ("dependencies", "")]),
                ),
            );
        }
    }
    write(&mut w, Event::End(BytesEnd::new("Outputs")));
    write(&mut w, Event::Start(BytesStart::new("InitialUnknowns")));
    let eigenvalue_bounds = [
        Field::Law(Parameter::LambdaMinInvM),
        Field::Law(Parameter::LambdaMaxInvM),
    ];
    for (position, variable) in list.iter().enumerate() {
        let depends_on: Vec<Location> = match variable.location {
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
            _ => continue,
        };
        let index = (position + 1).to_string();
        let dependencies = depends_on
            .into_iter()
            .filter_map(index_of)
            .collect::<Vec<_>>()
            .join(" ");
        write(
            &mut w,
            Event::Empty(BytesStart::new("Unknown").with_attributes([
                ("index", index.as_str()),
                ("dependencies", dependencies.as_str()),
            ])),
        );
    }
    write(&mut w, Event::End(BytesEnd::new("InitialUnknowns")));
    write(&mut w, Event::End(BytesEnd::new("ModelStructure")));
    write(&mut w, Event::End(BytesEnd::new("fmiModelDescription")));
    let mut text = String::from_utf8(w.into_inner()).expect("the description is UTF-8");
    text.push('\n');
    text
}

/// What the binary learns from the description packaged beside its resources.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PackagedDescription {
    pub dof: usize,
    pub guid: String,
}

/// The local path of a `file:` URI (`file:///p`, `file://localhost/p`, `file:/p`),
/// percent-decoded.
pub fn path_from_file_uri(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .ok_or_else(|| format!("fmuResourceLocation = '{uri}': expected a file: URI"))?;
    let bytes = rest.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            match hex {
                Some(byte) => {
                    decoded.push(byte);
                    i += 3;
                    continue;
                }
                None => return Err(format!("fmuResourceLocation = '{uri}': bad percent escape")),
            }
        }
        decoded.push(bytes[i]);
        i += 1;
    }
    let path = String::from_utf8(decoded)
        .map_err(|_| format!("fmuResourceLocation = '{uri}': not UTF-8 once decoded"))?;
    Ok(PathBuf::from(path))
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
    let (expected, expected_guid) = model_description(dof);
    if text != expected {
        return Err(format!(
            "{}: this binary writes another description for {dof} joints (guid {expected_guid}, file has {guid}); repackage the FMU with this binary",
            path.display()
        ));
    }
    Ok(PackagedDescription { dof, guid })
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
