//! The model description: generated from the table, kept in the repository for
//! n = 2, read by an independent parser (fmi-schema) for several n.

use fmi_schema::fmi2::{Causality, Fmi2ModelDescription, ScalarVariableElement, Variability};
use ftc_fmu::description::{model_description, path_from_file_uri};
use ftc_fmu::variables::variables;
use ftc_packaging::documentation::markdown_table;
use std::path::Path;

#[test]
fn the_kept_description_is_the_generators_output() {
    let kept = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription/modelDescription.xml"),
    )
    .expect("modelDescription/modelDescription.xml is kept in the repository");
    assert!(
        kept == model_description(2).0,
        "modelDescription/modelDescription.xml differs from the generator's output for n = 2; \
         regenerate it with `cargo run -- describe > modelDescription/modelDescription.xml`"
    );
}

#[test]
fn fmi_schema_parses_every_description() {
    for n in [1, 2, 6, 7] {
        let (text, guid) = model_description(n);
        let parsed: Fmi2ModelDescription =
            text.parse().unwrap_or_else(|e| panic!("n = {n}: {e:?}"));
        assert_eq!(parsed.guid, guid);
        assert_eq!(parsed.fmi_version, "2.0");
        assert_eq!(parsed.model_name, "FiniteTimeController");
        let cs = parsed.co_simulation.as_ref().expect("a co-simulation FMU");
        assert_eq!(cs.model_identifier, "FiniteTimeController");
        let table = variables(n);
        let list = &parsed.model_variables.variables;
        assert_eq!(list.len(), table.len());
        assert_eq!(list.len(), 24 + 2 + 2 * n + 8 * n + n * n + 7 * n + 5);
        for (parsed, ours) in list.iter().zip(&table) {
            assert_eq!(parsed.name, ours.name);
            assert_eq!(parsed.value_reference, ours.value_reference);
        }
        let inputs = list
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .count();
        assert_eq!(inputs, 8 * n + n * n);
        let outputs: Vec<_> = list
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .collect();
        assert_eq!(outputs.len(), 7 * n + 5);
        assert_eq!(parsed.model_structure.outputs.unknowns.len(), outputs.len());
        for unknown in &parsed.model_structure.outputs.unknowns {
            // fmi-schema reads a missing list as empty too, so the text is checked as well.
            assert!(
                unknown.dependencies.is_empty(),
                "outputs have no direct feedthrough"
            );
            let declared = format!("<Unknown index=\"{}\" dependencies=\"\"/>", unknown.index);
            assert!(text.contains(&declared), "{declared} is missing");
        }
        for v in list.iter().filter(|v| v.causality == Causality::Input) {
            assert_eq!(v.variability, Some(Variability::Continuous));
            assert!(
                matches!(&v.elem, ScalarVariableElement::Real(real) if real.start.is_some()),
                "{} has a start",
                v.name
            );
        }
        let m_hat_diagonal = list
            .iter()
            .find(|v| v.name == format!("M_hat[{n},{n}]"))
            .unwrap();
        assert!(
            matches!(&m_hat_diagonal.elem, ScalarVariableElement::Real(real) if real.start == Some(1.0))
        );
    }
}

/// rust-fmi's FMI 3.0 parser (strict about every attribute and element)
/// reads the FMI 3.0 descriptions (arrays, with and without a packaged
/// model, and scalars), each unit through a declared type.
#[test]
fn fmi_schema_parses_the_fmi3_descriptions() {
    use fmi_schema::traits::FmiModelDescription;
    use ftc_fmu::fmi3::Form;
    let forms = [Form::arrays(None), Form::arrays(Some(7)), Form::scalars(3)];
    for form in forms {
        let (text, token) = ftc_fmu::fmi3::description::model_description_of(form);
        let parsed = fmi_schema::fmi3::Fmi3ModelDescription::deserialize(&text)
            .unwrap_or_else(|e| panic!("{form:?}: {e:?}"));
        assert_eq!(parsed.instantiation_token, token);
        assert_eq!(parsed.fmi_version, "3.0");
        let types: Vec<(String, Option<String>)> = parsed
            .type_definitions
            .iter()
            .flat_map(|t| &t.type_definitions)
            .filter_map(|t| match t {
                fmi_schema::fmi3::TypeDefinition::Float64(t) => {
                    Some((t.name.clone(), t.unit.clone()))
                }
                _ => None,
            })
            .collect();
        let v = parsed.model_variables.float64();
        let torque_name = if form.scalars.is_some() { "v[1]" } else { "v" };
        let torque = v.iter().find(|v| v.name == torque_name).unwrap();
        let declared = torque.declared_type.clone().unwrap();
        assert!(
            types.contains(&(declared.clone(), Some("N.m".into()))),
            "{declared} in {types:?}"
        );
    }
}

#[test]
fn the_guid_changes_when_and_only_when_the_description_does() {
    let guids: Vec<String> = (1..=8).map(|n| model_description(n).1).collect();
    for (i, a) in guids.iter().enumerate() {
        assert_eq!(a.len(), 38);
        for b in &guids[i + 1..] {
            assert_ne!(a, b);
        }
    }
    assert_eq!(
        model_description(3),
        model_description(3),
        "the generator is deterministic"
    );
}

#[test]
fn file_uris_decode() {
    assert_eq!(
        path_from_file_uri("file:///tmp/a%20b/resources").unwrap(),
        Path::new("/tmp/a b/resources")
    );
    assert_eq!(
        path_from_file_uri("file://localhost/x/resources/").unwrap(),
        Path::new("/x/resources/")
    );
    assert_eq!(
        path_from_file_uri("file:/x/resources").unwrap(),
        Path::new("/x/resources")
    );
    assert!(path_from_file_uri("http://x/resources")
        .unwrap_err()
        .contains("expected a file: URI"));
    assert!(path_from_file_uri("file:///x%zz")
        .unwrap_err()
        .contains("bad percent escape"));
}

/// A master on Windows hands `file:///C:/...`: the path is the drive's, with
/// no slash before its letter; elsewhere the text is kept as it is.
#[test]
fn a_windows_drive_loses_the_slash_before_its_letter() {
    use ftc_fmu::description::file_uri_path;
    let uri = "file:///C:/Users/A%20B/fmu/resources";
    assert_eq!(
        file_uri_path(uri, true).unwrap(),
        "C:/Users/A B/fmu/resources"
    );
    assert_eq!(file_uri_path("file:///Z:", true).unwrap(), "Z:");
    assert_eq!(
        file_uri_path(uri, false).unwrap(),
        "/C:/Users/A B/fmu/resources"
    );
    assert_eq!(file_uri_path("file:///tmp/r", true).unwrap(), "/tmp/r");
    // The other forms Windows masters hand, with non-ASCII folder names.
    let folder = "C:/Users/Zoë Müller/模型/resources";
    for uri in [
        "file:///C:/Users/Zo%C3%AB%20M%C3%BCller/%E6%A8%A1%E5%9E%8B/resources",
        "file:/C:/Users/Zo%C3%AB%20M%C3%BCller/%E6%A8%A1%E5%9E%8B/resources",
        "file://localhost/C:/Users/Zo%C3%AB%20M%C3%BCller/%E6%A8%A1%E5%9E%8B/resources",
        "file:///C:/Users/Zoë Müller/模型/resources",
    ] {
        assert_eq!(file_uri_path(uri, true).unwrap(), folder, "{uri}");
    }
    assert_eq!(
        file_uri_path("file://server/share/fmu/resources", true).unwrap(),
        "//server/share/fmu/resources"
    );
    assert!(file_uri_path("file://server/share", false)
        .unwrap_err()
        .contains("names another host"));
    assert_eq!(
        file_uri_path("file://localhost/tmp/a%20b", false).unwrap(),
        "/tmp/a b"
    );
}

#[test]
fn the_manuals_variable_table_is_the_generated_one() {
    let manual =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/manual.md"))
            .unwrap();
    assert!(
        manual.contains(&markdown_table()),
        "docs/manual.md's variable table differs from the table in the code; regenerate it with \
         `cargo run -- describe --variables`"
    );
}
