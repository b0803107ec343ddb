//! The FMI 3.0 modelDescription.xml, from the same variable table: `time`,
//! the structural parameter `n`, then one variable per row of the table, an
//! array over the joints where the row is per joint or a matrix.

use super::{element_reference, row_reference, Form, DEFAULT_DOF, DOF_REFERENCE, TIME_REFERENCE};
use crate::description::{initial_dependencies, model_info, start_text, start_value};
use crate::parameters;
use crate::variables::{
    array_variables, variables, Causality, Location, Shape, Variability, MAX_DOF,
};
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
    model_description_of(Form::arrays(packaged))
}

/// The description of the FMU of `form`, and its instantiation token.
pub fn model_description_of(form: Form) -> (String, String) {
    let placeholder = "{TOKEN}";
    with_guid(&render(placeholder, form), placeholder)
}

/// The token the master must pass to `fmi3InstantiateCoSimulation` of the
/// FMU without a nominal model.
pub fn instantiation_token() -> &'static str {
    static TOKEN: OnceLock<String> = OnceLock::new();
    TOKEN.get_or_init(|| model_description().1)
}

/// The form of the FMU whose description has `token`, among those with a
/// nominal model of `packaged` joints (or none): arrays, or scalars for one
/// `n` (that of the model, or any without one).
pub fn form_of_token(token: &str, packaged: Option<usize>) -> Option<Form> {
    static SCALAR_TOKENS: OnceLock<Vec<String>> = OnceLock::new();
    let arrays = Form::arrays(packaged);
    if let Some(joints) = packaged {
        let scalars = Form {
            packaged,
            scalars: Some(joints),
        };
        return [arrays, scalars]
            .into_iter()
            .find(|&form| model_description_of(form).1 == token);
    }
    if token == instantiation_token() {
        return Some(arrays);
    }
    let tokens = SCALAR_TOKENS.get_or_init(|| {
        (1..=MAX_DOF)
            .map(|n| model_description_of(Form::scalars(n)).1)
            .collect()
    });
    let n = tokens.iter().position(|t| t == token)? + 1;
    Some(Form::scalars(n))
}

/// The name of the Float64 type of `unit`: `N.m/s2` -> `N m per s2`.
fn declared_type(unit: &str) -> String {
    unit.replace('/', " per ").replace('.', " ")
}

fn render(token: &str, form: Form) -> String {
    let info = model_info(MODEL_NAME);
    let n = form.fixed_dof().unwrap_or(DEFAULT_DOF);
    let defaults = parameters::start_parameters(form.packaged.is_some());
    let rows = array_variables();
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
    let (dof_min, dof_max) = match form.fixed_dof() {
        Some(joints) => (joints.to_string(), joints.to_string()),
        None => ("1".to_string(), MAX_DOF.to_string()),
    };
    let dof_description = if form.scalars.is_some() {
        "number of joints: fixed, every per-joint variable is declared element by element"
    } else {
        "number of joints: the size of every per-joint array (n x n for M_hat); set in Configuration Mode"
    };
    write(
        &mut w,
        Event::Empty(BytesStart::new("UInt64").with_attributes([
            ("name", "n"),
            ("valueReference", dof_reference.as_str()),
            ("causality", "structuralParameter"),
            ("variability", "fixed"),
            ("initial", "exact"),
            ("description", dof_description),
            ("min", dof_min.as_str()),
            ("max", dof_max.as_str()),
            ("start", dof_start.as_str()),
        ])),
    );
    let start = |location: Location| start_value(location, n, &defaults).map(start_text);
    let mut declared = Vec::new();
    if form.scalars.is_some() {
        for variable in variables(n) {
            let reference = element_reference(variable.value_reference);
            let head = Head {
                type_name: variable.scalar_type.fmi3_name(),
                name: &variable.name,
                reference,
                description: &variable.description,
                causality: variable.causality,
                variability: variable.variability,
                initial: variable.initial,
                unit: variable.unit,
            };
            let element = head.element(start(variable.location));
            write(&mut w, Event::Empty(element));
            declared.push(Declared {
                reference,
                causality: variable.causality,
                locations: vec![variable.location],
            });
        }
    } else {
        for (index, row) in rows.iter().enumerate() {
            let reference = row_reference(index);
            let locations: Vec<Location> = (0..row.shape.len(n))
                .map(|flat| row.location(n, flat))
                .collect();
            let starts: Option<Vec<String>> = locations.iter().map(|&l| start(l)).collect();
            let head = Head {
                type_name: row.scalar_type.fmi3_name(),
                name: row.name,
                reference,
                description: row.description,
                causality: row.causality,
                variability: row.variability,
                initial: row.initial,
                unit: row.unit,
            };
            let element = head.element(starts.map(|s| s.join(" ")));
            let dimensions = match row.shape {
                Shape::Scalar => 0,
                Shape::Vector => 1,
                Shape::Matrix => 2,
            };
            if dimensions == 0 {
                write(&mut w, Event::Empty(element));
            } else {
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
                write(&mut w, Event::End(BytesEnd::new(head.type_name)));
            }
            declared.push(Declared {
                reference,
                causality: row.causality,
                locations,
            });
        }
    }
    write(&mut w, Event::End(BytesEnd::new("ModelVariables")));
    write_model_structure(&mut w, &declared);
    write(&mut w, Event::End(BytesEnd::new("fmiModelDescription")));
    let mut text = String::from_utf8(w.into_inner()).expect("the description is UTF-8");
    text.push('\n');
    text
}

/// A variable the description declares: its value reference, its causality
/// and the table locations of its elements.
struct Declared {
    reference: u32,
    causality: Causality,
    locations: Vec<Location>,
}

/// What a variable's element says of it before its dimensions.
struct Head<'a> {
    type_name: &'static str,
    name: &'a str,
    reference: u32,
    description: &'a str,
    causality: Causality,
    variability: Variability,
    initial: Option<crate::variables::Initial>,
    unit: Option<&'static str>,
}

impl Head<'_> {
    fn element(&self, start: Option<String>) -> BytesStart<'static> {
        let reference = self.reference.to_string();
        let mut element = BytesStart::new(self.type_name).with_attributes([
            ("name", self.name),
            ("valueReference", reference.as_str()),
            ("description", self.description),
            ("causality", Causality::name(self.causality)),
            ("variability", Variability::name(self.variability)),
        ]);
        if let Some(initial) = self.initial {
            element.push_attribute(("initial", initial.name()));
        }
        if let Some(unit) = self.unit {
            element.push_attribute(("declaredType", declared_type(unit).as_str()));
        }
        if let Some(start) = start {
            element.push_attribute(("start", start.as_str()));
        }
        element.into_owned()
    }
}

/// The outputs (none depends on an input) and the initial unknowns, each
/// with the declared variables its initial value depends on.
fn write_model_structure(w: &mut Writer<Vec<u8>>, declared: &[Declared]) {
    let mut write = |event: Event| w.write_event(event).expect("writing to memory");
    let references_of = |locations: Vec<Location>| -> String {
        let mut found: Vec<u32> = declared
            .iter()
            .filter(|d| d.locations.iter().any(|l| locations.contains(l)))
            .map(|d| d.reference)
            .collect();
        found.sort_unstable();
        found
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(" ")
    };
    write(Event::Start(BytesStart::new("ModelStructure")));
    for variable in declared.iter().filter(|d| d.causality == Causality::Output) {
        let reference = variable.reference.to_string();
        write(Event::Empty(BytesStart::new("Output").with_attributes([
            ("valueReference", reference.as_str()),
            ("dependencies", ""),
        ])));
    }
    for variable in declared {
        if let Some(dependencies) = initial_dependencies(variable.locations[0]) {
            let reference = variable.reference.to_string();
            write(Event::Empty(
                BytesStart::new("InitialUnknown").with_attributes([
                    ("valueReference", reference.as_str()),
                    ("dependencies", references_of(dependencies).as_str()),
                ]),
            ));
        }
    }
    write(Event::End(BytesEnd::new("ModelStructure")));
}
