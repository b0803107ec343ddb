//! Writing a modelDescription.xml from an FMU's rows, and the resources path
//! an instance is given.

use crate::digest::with_guid;
use crate::Category;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;
use std::path::PathBuf;

/// What the header and the `CoSimulation` element say about an FMU.
pub struct ModelInfo<'a> {
    /// The model name, which is also its `modelIdentifier`.
    pub name: &'a str,
    pub description: &'a str,
    pub stop_time: f64,
    pub step_size: f64,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    /// Each unit with its exponents of kg, m, s and rad.
    pub units: &'a [(&'a str, [i32; 4])],
}

/// One `ScalarVariable`, its attributes already in the standard's words.
pub struct VariableRow<'a> {
    pub name: &'a str,
    pub value_reference: u32,
    pub description: &'a str,
    pub causality: &'static str,
    pub variability: &'static str,
    pub initial: Option<&'static str>,
    /// `Real` or `Integer`.
    pub type_name: &'static str,
    pub unit: Option<&'a str>,
    pub start: Option<String>,
    pub min: Option<String>,
    pub max: Option<String>,
}

/// An entry of `ModelStructure`: the variable at 1-based `index` of
/// `ModelVariables`, depending on those listed (`None`: on all of them).
pub struct Unknown {
    pub index: usize,
    pub dependencies: Option<Vec<usize>>,
}

/// Rust's shortest round-trip form, which every XML double parser reads back exactly.
pub fn format_real(x: f64) -> String {
    format!("{x:?}")
}

/// The description's text and its GUID (the hash of the text without it).
pub fn model_description(
    info: &ModelInfo,
    variables: &[VariableRow],
    outputs: &[Unknown],
    initial_unknowns: &[Unknown],
) -> (String, String) {
    let placeholder = "{GUID}";
    let text = render(info, variables, outputs, initial_unknowns, placeholder);
    with_guid(&text, placeholder)
}

fn render(
    info: &ModelInfo,
    variables: &[VariableRow],
    outputs: &[Unknown],
    initial_unknowns: &[Unknown],
    guid: &str,
) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let write =
        |w: &mut Writer<Vec<u8>>, event: Event| w.write_event(event).expect("writing to memory");
    let flag = |b: bool| if b { "true" } else { "false" };
    write_root(
        &mut w,
        "2.0",
        info,
        ("guid", guid),
        &[("numberOfEventIndicators", "0")],
    );
    let order = info.max_output_derivative_order.to_string();
    write(
        &mut w,
        Event::Empty(BytesStart::new("CoSimulation").with_attributes([
            ("modelIdentifier", info.name),
            ("needsExecutionTool", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canInterpolateInputs", flag(info.can_interpolate_inputs)),
            ("maxOutputDerivativeOrder", order.as_str()),
            ("canRunAsynchronuously", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "true"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ])),
    );

    write_units(&mut w, info);
    write_categories_experiment(&mut w, info);

    write(&mut w, Event::Start(BytesStart::new("ModelVariables")));
    for variable in variables {
        let value_reference = variable.value_reference.to_string();
        let mut element = BytesStart::new("ScalarVariable").with_attributes([
            ("name", variable.name),
            ("valueReference", value_reference.as_str()),
            ("description", variable.description),
            ("causality", variable.causality),
            ("variability", variable.variability),
        ]);
        if let Some(initial) = variable.initial {
            element.push_attribute(("initial", initial));
        }
        write(&mut w, Event::Start(element));
        let mut value = BytesStart::new(variable.type_name);
        if let Some(unit) = variable.unit {
            value.push_attribute(("unit", unit));
        }
        for (name, attribute) in [
            ("start", &variable.start),
            ("min", &variable.min),
            ("max", &variable.max),
        ] {
            if let Some(text) = attribute {
                value.push_attribute((name, text.as_str()));
            }
        }
        write(&mut w, Event::Empty(value));
        write(&mut w, Event::End(BytesEnd::new("ScalarVariable")));
    }
    write(&mut w, Event::End(BytesEnd::new("ModelVariables")));

    write(&mut w, Event::Start(BytesStart::new("ModelStructure")));
    for (section, unknowns) in [("Outputs", outputs), ("InitialUnknowns", initial_unknowns)] {
        write(&mut w, Event::Start(BytesStart::new(section)));
        for unknown in unknowns {
            let index = unknown.index.to_string();
            let mut element =
                BytesStart::new("Unknown").with_attributes([("index", index.as_str())]);
            if let Some(dependencies) = &unknown.dependencies {
                let list: Vec<String> = dependencies.iter().map(|d| d.to_string()).collect();
                element.push_attribute(("dependencies", list.join(" ").as_str()));
            }
            write(&mut w, Event::Empty(element));
        }
        write(&mut w, Event::End(BytesEnd::new(section)));
    }
    write(&mut w, Event::End(BytesEnd::new("ModelStructure")));
    write(&mut w, Event::End(BytesEnd::new("fmiModelDescription")));
    let mut text = String::from_utf8(w.into_inner()).expect("the description is UTF-8");
    text.push('\n');
    text
}

/// The XML declaration and the opening `fmiModelDescription` of `info` for
/// `fmi_version`, named by `identity` (FMI 2.0's `guid`, FMI 3.0's
/// `instantiationToken`), with `extra` attributes after the common ones.
pub fn write_root(
    w: &mut Writer<Vec<u8>>,
    fmi_version: &str,
    info: &ModelInfo,
    identity: (&str, &str),
    extra: &[(&str, &str)],
) {
    let generation_tool = format!("finite-time-controller {}", env!("CARGO_PKG_VERSION"));
    let root = BytesStart::new("fmiModelDescription")
        .with_attributes([
            ("fmiVersion", fmi_version),
            ("modelName", info.name),
            identity,
            ("description", info.description),
            ("version", env!("CARGO_PKG_VERSION")),
            ("generationTool", generation_tool.as_str()),
            ("variableNamingConvention", "structured"),
        ])
        .with_attributes(extra.iter().copied());
    for event in [
        Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)),
        Event::Start(root),
    ] {
        w.write_event(event).expect("writing to memory");
    }
}

/// What follows the interface element in both versions of the standard:
/// `UnitDefinitions`, then (after FMI 3.0's `TypeDefinitions`) what
/// [`write_categories_experiment`] writes.
pub fn write_units(w: &mut Writer<Vec<u8>>, info: &ModelInfo) {
    let write =
        |w: &mut Writer<Vec<u8>>, event: Event| w.write_event(event).expect("writing to memory");
    write(w, Event::Start(BytesStart::new("UnitDefinitions")));
    for (name, [kg, m, s, rad]) in info.units {
        write(
            w,
            Event::Start(BytesStart::new("Unit").with_attributes([("name", *name)])),
        );
        let exponents: Vec<(&str, String)> = [("kg", kg), ("m", m), ("s", s), ("rad", rad)]
            .into_iter()
            .filter(|(_, e)| **e != 0)
            .map(|(base, e)| (base, e.to_string()))
            .collect();
        write(
            w,
            Event::Empty(
                BytesStart::new("BaseUnit")
                    .with_attributes(exponents.iter().map(|(k, v)| (*k, v.as_str()))),
            ),
        );
        write(w, Event::End(BytesEnd::new("Unit")));
    }
    write(w, Event::End(BytesEnd::new("UnitDefinitions")));
}

/// `LogCategories` and `DefaultExperiment`.
pub fn write_categories_experiment(w: &mut Writer<Vec<u8>>, info: &ModelInfo) {
    let write =
        |w: &mut Writer<Vec<u8>>, event: Event| w.write_event(event).expect("writing to memory");
    write(w, Event::Start(BytesStart::new("LogCategories")));
    for category in Category::ALL {
        write(
            w,
            Event::Empty(BytesStart::new("Category").with_attributes([
                ("name", category.name()),
                ("description", category.description()),
            ])),
        );
    }
    write(w, Event::End(BytesEnd::new("LogCategories")));

    let (stop, step) = (format_real(info.stop_time), format_real(info.step_size));
    write(
        w,
        Event::Empty(BytesStart::new("DefaultExperiment").with_attributes([
            ("startTime", "0"),
            ("stopTime", stop.as_str()),
            ("stepSize", step.as_str()),
        ])),
    );
}

/// The local path of a `file:` URI (`file:///p`, `file://localhost/p`, `file:/p`),
/// percent-decoded; on Windows a drive's path loses the slash before its
/// letter (`file:///C:/Users/x` is `C:/Users/x`) and a host's is a UNC path
/// (`file://server/share` is `//server/share`).
pub fn path_from_file_uri(uri: &str) -> Result<PathBuf, String> {
    file_uri_path(uri, cfg!(windows)).map(PathBuf::from)
}

/// The path text of the `file:` URI `uri`, for Windows or for the others.
pub fn file_uri_path(uri: &str, windows: bool) -> Result<String, String> {
    let (rest, host) = if let Some(rest) = uri.strip_prefix("file://localhost/") {
        (&uri[uri.len() - rest.len() - 1..], false)
    } else if let Some(rest) = uri.strip_prefix("file://") {
        (rest, !rest.starts_with('/'))
    } else if let Some(rest) = uri.strip_prefix("file:") {
        (rest, false)
    } else {
        return Err(format!(
            "fmuResourceLocation = '{uri}': expected a file: URI"
        ));
    };
    if host && !windows {
        return Err(format!(
            "fmuResourceLocation = '{uri}': names another host; expected a local file: URI"
        ));
    }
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
    let drive = path
        .as_bytes()
        .get(..3)
        .is_some_and(|head| head[0] == b'/' && head[1].is_ascii_alphabetic() && head[2] == b':');
    Ok(if host {
        // file://server/share/x is the UNC path //server/share/x.
        format!("//{path}")
    } else if windows && drive {
        path[1..].to_string()
    } else {
        path
    })
}
