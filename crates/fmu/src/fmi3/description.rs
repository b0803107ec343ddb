//! The FMI 3.0 modelDescription.xml, from the same variable table: `time`,
//! the structural parameter `n`, then one variable per row of the table, an
//! array over the joints where the row is per joint or a matrix.

use super::{row_reference, DEFAULT_DOF, DOF_REFERENCE, TIME_REFERENCE};
use crate::description::{initial_dependencies, model_info, start_text, start_value};
use crate::parameters;
use crate::variables::{array_variables, Causality, Shape, Variability, MAX_DOF};
use ftc_fmi2_export::description::{write_categories_experiment, write_root, write_units};
use ftc_fmi2_export::digest::with_guid;
use quick_xml::events::{BytesEnd, BytesStart, Event};
use quick_xml::Writer;
use std::sync::OnceLock;

/// The model identifier, and the name of the FMI 3.0 FMU's file.
pub const MODEL_NAME: &str = "FiniteTimeController3";

/// The FMI 3.0 description and its instantiation token.
pub fn model_description() -> (String, String) {
    model_description_for(None)
}

/// The description of the FMU with a nominal model of `packaged` joints in
/// its resources (`n` is then fixed at that number and `inertia_estimate`
/// starts at 2), or without one, and its instantiation token.
pub fn model_description_for(packaged: Option<usize>) -> (String, String) {
    let placeholder = "{TOKEN}";
    with_guid(&render(placeholder, packaged), placeholder)
}

/// The token the master must pass to `fmi3InstantiateCoSimulation` of the
/// FMU without a nominal model.
pub fn instantiation_token() -> &'static str {
    static TOKEN: OnceLock<String> = OnceLock::new();
    TOKEN.get_or_init(|| model_description().1)
}

/// The name of the Float64 type of `unit`: `N.m/s2` -> `N m per s2`.
fn declared_type(unit: &str) -> String {
    unit.replace('/', " per ").replace('.', " ")
}

fn render(token: &str, packaged: Option<usize>) -> String {
    let info = model_info(MODEL_NAME);
    let n = packaged.unwrap_or(DEFAULT_DOF);
    let defaults = parameters::start_parameters(packaged.is_some());
    let rows = array_variables();
    let reference = |index: usize| row_reference(index).to_string();
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let write =
        |w: &mut Writer<Vec<u8>>, event: Event| w.write_event(event).expect("writing to memory");
    write_root(&mut w, "3.0", &info, ("instantiationToken", token), &[]);
    let order = info.max_output_derivative_order.to_string();
    write(
        &mut w,
        Event::Empty(BytesStart::new("CoSimulation").with_attributes([
            ("modelIdentifier", info.name),
            ("needsExecutionTool", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canGetAndSetFMUState", "true"),
            ("canSerializeFMUState", "true"),
            ("providesDirectionalDerivatives", "false"),
            ("providesAdjointDerivatives", "false"),
            ("providesPerElementDependencies", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            ("maxOutputDerivativeOrder", order.as_str()),
            ("providesIntermediateUpdate", "false"),
            ("mightReturnEarlyFromDoStep", "false"),
            ("canReturnEarlyAfterIntermediateUpdate", "false"),
            ("hasEventMode", "false"),
            ("providesEvaluateDiscreteStates", "false"),
        ])),
    );
    write_units(&mut w, &info);
    // A Float64 variable's unit comes from its declared type, the form every
    // FMI 3.0 reader takes (some refuse `unit` on the variable itself).
    let mut units: Vec<&str> = rows.iter().filter_map(|row| row.unit).collect();
    units.sort_unstable();
    units.dedup();
    write(&mut w, Event::Start(BytesStart::new("TypeDefinitions")));
    for unit in &units {
        let name = declared_type(unit);
        write(
            &mut w,
            Event::Empty(
                BytesStart::new("Float64Type")
                    .with_attributes([("name", name.as_str()), ("unit", unit)]),
            ),
        );
    }
    write(&mut w, Event::End(BytesEnd::new("TypeDefinitions")));
    write_categories_experiment(&mut w, &info);

    write(&mut w, Event::Start(BytesStart::new("ModelVariables")));
    let time_reference = TIME_REFERENCE.to_string();
    write(
        &mut w,
        Event::Empty(BytesStart::new("Float64").with_attributes([
            ("name", "time"),
            ("valueReference", time_reference.as_str()),
            ("causality", "independent"),
            ("variability", "continuous"),
            ("description", "simulation time"),
        ])),
    );
    let (dof_reference, dof_start) = (DOF_REFERENCE.to_string(), n.to_string());
    let (dof_min, dof_max) = match packaged {
        Some(joints) => (joints.to_string(), joints.to_string()),
        None => ("1".to_string(), MAX_DOF.to_string()),
    };
    write(
        &mut w,
        Event::Empty(BytesStart::new("UInt64").with_attributes([
            ("name", "n"),
            ("valueReference", dof_reference.as_str()),
            ("causality", "structuralParameter"),
            ("variability", "fixed"),
            ("initial", "exact"),
            ("description", "number of joints: the size of every per-joint array (n x n for M_hat); set in Configuration Mode"),
            ("min", dof_min.as_str()),
            ("max", dof_max.as_str()),
            ("start", dof_start.as_str()),
        ])),
    );
    for (index, row) in rows.iter().enumerate() {
        let type_name = row.scalar_type.fmi3_name();
        let value_reference = reference(index);
        let mut element = BytesStart::new(type_name).with_attributes([
            ("name", row.name),
            ("valueReference", value_reference.as_str()),
            ("description", row.description),
            ("causality", Causality::name(row.causality)),
            ("variability", Variability::name(row.variability)),
        ]);
        if let Some(initial) = row.initial {
            element.push_attribute(("initial", initial.name()));
        }
        if let Some(unit) = row.unit {
            element.push_attribute(("declaredType", declared_type(unit).as_str()));
        }
        let start: Option<Vec<String>> = (0..row.shape.len(n))
            .map(|flat| start_value(row.location(n, flat), n, &defaults).map(start_text))
            .collect();
        if let Some(start) = start {
            element.push_attribute(("start", start.join(" ").as_str()));
        }
        let dimensions = match row.shape {
            Shape::Scalar => 0,
            Shape::Vector => 1,
            Shape::Matrix => 2,
        };
        if dimensions == 0 {
            write(&mut w, Event::Empty(element));
            continue;
        }
        write(&mut w, Event::Start(element));
        for _ in 0..dimensions {
            write(
                &mut w,
                Event::Empty(
                    BytesStart::new("Dimension")
                        .with_attributes([("valueReference", dof_reference.as_str())]),
                ),
            );
        }
        write(&mut w, Event::End(BytesEnd::new(type_name)));
    }
    write(&mut w, Event::End(BytesEnd::new("ModelVariables")));

    // The rows each variable of `locations` lies in, as value references.
    let references_of = |locations: Vec<crate::variables::Location>| -> String {
        let mut found: Vec<usize> = locations
            .iter()
            .filter_map(|location| {
                rows.iter().position(|row| {
                    (0..row.shape.len(n)).any(|flat| row.location(n, flat) == *location)
                })
            })
            .collect();
        found.sort_unstable();
        found.dedup();
        found
            .into_iter()
            .map(reference)
            .collect::<Vec<_>>()
            .join(" ")
    };
    write(&mut w, Event::Start(BytesStart::new("ModelStructure")));
    for (index, row) in rows.iter().enumerate() {
        if row.causality == Causality::Output {
            write(
                &mut w,
                Event::Empty(BytesStart::new("Output").with_attributes([
                    ("valueReference", reference(index).as_str()),
                    ("dependencies", ""),
                ])),
            );
        }
    }
    for (index, row) in rows.iter().enumerate() {
        if let Some(dependencies) = initial_dependencies(row.location(n, 0)) {
            write(
                &mut w,
                Event::Empty(BytesStart::new("InitialUnknown").with_attributes([
                    ("valueReference", reference(index).as_str()),
                    ("dependencies", references_of(dependencies).as_str()),
                ])),
            );
        }
    }
    write(&mut w, Event::End(BytesEnd::new("ModelStructure")));
    write(&mut w, Event::End(BytesEnd::new("fmiModelDescription")));
    let mut text = String::from_utf8(w.into_inner()).expect("the description is UTF-8");
    text.push('\n');
    text
}
