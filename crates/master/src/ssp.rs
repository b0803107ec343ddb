//! SSP 1.0 system structures: the text of `SystemStructure.ssd` and of one
//! parameter set (`.ssv`), written and read back; and a system of FMUs loaded
//! from an `.ssp` file, its parameters applied, ready to step.
//!
//! What is written: components that are FMUs, connections between their
//! connectors, each component's parameters as an inline parameter set bound
//! to it (the form libcosim, OMSimulator and fmpy's reader all take), the
//! default experiment, and the communication step in OpenModelica's
//! annotation of the system. What is read: the same, and parameter sets in `.ssv`
//! files bound to a component or to the system (names then qualified as
//! `component.variable`). Nested systems, signal dictionaries,
//! transformations and parameter mappings are refused with their element's
//! name.

use crate::system::{Component, Connection, Coupling, Port, System};
use crate::{CallError, Fmu};
use quick_xml::events::{BytesStart, Event};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const NAMESPACES: &str = concat!(
    r#"xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" "#,
    r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" "#,
    r#"xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" "#,
    r#"xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd""#
);

/// The name of the one system of the files written here, under the file's
/// own name (`model.root.controller.v[1]` in OMSimulator's terms).
pub const SYSTEM: &str = "root";

/// A component: its name in connections and its FMU inside the archive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComponentSource {
    pub name: String,
    /// Relative to the archive's root (`resources/ArmPlant.fmu`).
    pub source: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParameterValue {
    Real(f64),
    Integer(i32),
}

impl ParameterValue {
    fn type_name(self) -> &'static str {
        match self {
            ParameterValue::Real(_) => "Real",
            ParameterValue::Integer(_) => "Integer",
        }
    }

    fn text(self) -> String {
        match self {
            ParameterValue::Real(x) => format!("{x:?}"),
            ParameterValue::Integer(i) => i.to_string(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    pub at: Port,
    pub value: ParameterValue,
}

/// A system of FMUs as an SSP describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemStructure {
    /// The file's name for the system, an identifier (OMSimulator calls the
    /// imported model by it).
    pub name: String,
    pub description: String,
    pub components: Vec<ComponentSource>,
    pub connections: Vec<Connection>,
    pub parameters: Vec<Parameter>,
    pub start_time: f64,
    pub stop_time: f64,
    /// The communication step the system is meant to run at, written as
    /// OpenModelica's annotation of the system (OMSimulator gives a system its
    /// master and step only from it; other readers skip it).
    pub step_size: Option<f64>,
}

fn escape(text: &str) -> String {
    quick_xml::escape::escape(text).into_owned()
}

/// `text` as an identifier: letters, digits and `_`, not starting with a
/// digit (`two-link sines` -> `two_link_sines`); `system` if nothing is left.
pub fn identifier(text: &str) -> String {
    let mut out = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c);
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    let out = out.trim_end_matches('_');
    match out.chars().next() {
        None => "system".into(),
        Some(c) if c.is_ascii_digit() => format!("_{out}"),
        Some(_) => out.into(),
    }
}

impl SystemStructure {
    /// Refuses components with the same name, and connections or parameters
    /// that name a component the system does not have.
    pub fn check(&self) -> Result<(), String> {
        let names: Vec<&str> = self.components.iter().map(|c| c.name.as_str()).collect();
        if let Some(name) = names
            .iter()
            .enumerate()
            .find_map(|(i, name)| names[..i].contains(name).then_some(name))
        {
            return Err(format!("component {name} is named twice"));
        }
        let ports = self
            .connections
            .iter()
            .flat_map(|c| [&c.from, &c.to])
            .chain(self.parameters.iter().map(|p| &p.at));
        for port in ports {
            if !names.contains(&port.component.as_str()) {
                return Err(format!(
                    "{port}: the system has no component {} (it has {})",
                    port.component,
                    names.join(", ")
                ));
            }
        }
        Ok(())
    }

    /// The connectors of `component`: each connected variable and parameter
    /// once, with its kind and type.
    fn connectors(&self, component: &str) -> Vec<(&str, &'static str, &'static str)> {
        let mut found: Vec<(&str, &'static str, &'static str)> = Vec::new();
        let ends = self
            .connections
            .iter()
            .flat_map(|c| [(&c.from, "output", "Real"), (&c.to, "input", "Real")])
            .chain(
                self.parameters
                    .iter()
                    .map(|p| (&p.at, "parameter", p.value.type_name())),
            );
        for (port, kind, type_name) in ends {
            if port.component == component && !found.iter().any(|(n, ..)| *n == port.variable) {
                found.push((&port.variable, kind, type_name));
            }
        }
        found
    }

    /// The text of `SystemStructure.ssd`.
    pub fn to_ssd(&self) -> String {
        let name = escape(&self.name);
        let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            x,
            "<ssd:SystemStructureDescription {NAMESPACES} version=\"1.0\" name=\"{name}\" generationTool=\"finite-time-controller {}\">",
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(
            x,
            "  <ssd:System name=\"{SYSTEM}\" description=\"{}\">",
            escape(&self.description)
        );
        x.push_str("    <ssd:Elements>\n");
        for component in &self.components {
            let _ = writeln!(
                x,
                "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">\n        <ssd:Connectors>",
                escape(&component.name),
                escape(&component.source)
            );
            for (variable, kind, type_name) in self.connectors(&component.name) {
                let _ = writeln!(
                    x,
                    "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{type_name}/></ssd:Connector>",
                    escape(variable)
                );
            }
            x.push_str("        </ssd:Connectors>\n");
            let parameters: Vec<&Parameter> = self
                .parameters
                .iter()
                .filter(|p| p.at.component == component.name)
                .collect();
            if !parameters.is_empty() {
                x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
                let _ = writeln!(
                    x,
                    "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">\n                <ssv:Parameters>",
                    escape(&component.name)
                );
                for p in parameters {
                    let _ = writeln!(
                        x,
                        "                  <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>",
                        escape(&p.at.variable),
                        p.value.type_name(),
                        p.value.text()
                    );
                }
                x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
            }
            x.push_str("      </ssd:Component>\n");
        }
        x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
        for c in &self.connections {
            let _ = writeln!(
                x,
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
                escape(&c.from.component),
                escape(&c.from.variable),
                escape(&c.to.component),
                escape(&c.to.variable)
            );
        }
        x.push_str("    </ssd:Connections>\n");
        if let Some(step) = self.step_size {
            x.push_str(&openmodelica_annotation(&format!(
                "<oms:SimulationInformation><oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{step:?}\"/></oms:SimulationInformation>"
            )));
        }
        x.push_str("  </ssd:System>\n");
        let _ = write!(
            x,
            "  <ssd:DefaultExperiment startTime=\"{:?}\" stopTime=\"{:?}\"",
            self.start_time, self.stop_time
        );
        if self.step_size.is_some() {
            x.push_str(">\n");
            x.push_str(&openmodelica_annotation(&format!(
                "<oms:SimulationInformation resultFile=\"{name}_res.mat\" loggingInterval=\"0.0\" bufferSize=\"10\"/>"
            )));
            x.push_str("  </ssd:DefaultExperiment>\n");
        } else {
            x.push_str("/>\n");
        }
        x.push_str("</ssd:SystemStructureDescription>\n");
        x
    }

    /// Reads `SystemStructure.ssd`; `parameter_set` gives the text of an
    /// `.ssv` file a binding names (relative to the archive's root).
    pub fn parse(
        ssd: &str,
        parameter_set: &mut dyn FnMut(&str) -> Result<String, String>,
    ) -> Result<SystemStructure, String> {
        let mut structure = SystemStructure {
            name: String::new(),
            description: String::new(),
            components: Vec::new(),
            connections: Vec::new(),
            parameters: Vec::new(),
            start_time: 0.0,
            stop_time: 1.0,
            step_size: None,
        };
        let mut systems = 0;
        // The component being read, and the parameter whose value comes next.
        let mut component: Option<String> = None;
        let mut parameter: Option<String> = None;
        let mut reader = quick_xml::Reader::from_str(ssd);
        loop {
            let event = reader
                .read_event()
                .map_err(|e| format!("SystemStructure.ssd: {e}"))?;
            let element = match &event {
                Event::Eof => break,
                Event::End(e) if e.local_name().as_ref() == b"Component" => {
                    component = None;
                    continue;
                }
                Event::Start(e) | Event::Empty(e) => e,
                _ => continue,
            };
            if read_parameter(
                element,
                component.as_deref(),
                &mut parameter,
                &mut structure.parameters,
            )? {
                continue;
            }
            match element.local_name().as_ref() {
                b"SystemStructureDescription" => structure.name = attribute(element, "name")?,
                b"System" => {
                    systems += 1;
                    if systems > 1 {
                        return Err(
                            "SystemStructure.ssd: a nested System; only one level of components is read".into(),
                        );
                    }
                    structure.description =
                        optional_attribute(element, "description")?.unwrap_or_default();
                }
                b"Component" => {
                    let name = attribute(element, "name")?;
                    let kind = optional_attribute(element, "type")?;
                    if kind
                        .as_deref()
                        .is_some_and(|k| k != "application/x-fmu-sharedlibrary")
                    {
                        return Err(format!(
                            "SystemStructure.ssd: component {name}: type {}; only FMUs are read",
                            kind.unwrap_or_default()
                        ));
                    }
                    structure.components.push(ComponentSource {
                        name: name.clone(),
                        source: attribute(element, "source")?,
                    });
                    component = matches!(event, Event::Start(_)).then_some(name);
                }
                b"Connection" => structure.connections.push(Connection {
                    from: Port {
                        component: attribute(element, "startElement")?,
                        variable: attribute(element, "startConnector")?,
                    },
                    to: Port {
                        component: attribute(element, "endElement")?,
                        variable: attribute(element, "endConnector")?,
                    },
                }),
                b"ParameterBinding" => {
                    if let Some(prefix) = optional_attribute(element, "prefix")? {
                        return Err(format!(
                            "SystemStructure.ssd: a ParameterBinding with prefix {prefix}; prefixes are not read"
                        ));
                    }
                    if let Some(source) = optional_attribute(element, "source")? {
                        let text = parameter_set(&source)?;
                        structure.parameters.extend(
                            parse_parameter_set(&text, component.as_deref())
                                .map_err(|e| format!("{source}: {e}"))?,
                        );
                    }
                }
                b"FixedStepMaster" => {
                    if let Some(h) = optional_attribute(element, "stepSize")? {
                        structure.step_size = Some(number(&h, "stepSize")?);
                    }
                }
                b"DefaultExperiment" => {
                    if let Some(t) = optional_attribute(element, "startTime")? {
                        structure.start_time = number(&t, "startTime")?;
                    }
                    if let Some(t) = optional_attribute(element, "stopTime")? {
                        structure.stop_time = number(&t, "stopTime")?;
                    }
                }
                name @ (b"SignalDictionary"
                | b"SignalDictionaryReference"
                | b"LinearTransformation"
                | b"BooleanMappingTransformation"
                | b"IntegerMappingTransformation"
                | b"EnumerationMappingTransformation"
                | b"ParameterMapping") => {
                    return Err(format!(
                        "SystemStructure.ssd: {} is not read",
                        String::from_utf8_lossy(name)
                    ))
                }
                _ => {}
            }
        }
        structure.check()?;
        Ok(structure)
    }
}

/// OpenModelica's vendor annotation holding `content`. OMSimulator takes a
/// system's master and step, and the default experiment's result file, only
/// from it (and warns on a default experiment without one).
fn openmodelica_annotation(content: &str) -> String {
    format!(
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>{content}</oms:Annotations>\n      </ssc:Annotation>\n    </ssd:Annotations>\n"
    )
}

fn optional_attribute(element: &BytesStart, name: &str) -> Result<Option<String>, String> {
    match element.try_get_attribute(name) {
        Ok(Some(a)) => a
            .unescape_value()
            .map(|v| Some(v.into_owned()))
            .map_err(|e| format!("{name}: {e}")),
        Ok(None) => Ok(None),
        Err(e) => Err(format!("{name}: {e}")),
    }
}

fn attribute(element: &BytesStart, name: &str) -> Result<String, String> {
    optional_attribute(element, name)?.ok_or_else(|| {
        format!(
            "{} without the attribute {name}",
            String::from_utf8_lossy(element.local_name().as_ref())
        )
    })
}

fn number(text: &str, what: &str) -> Result<f64, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("{what} = {text}: expected a number"))
}

/// Reads a `Parameter` element (remembering its name in `pending`) or the
/// `Real` / `Integer` value of the pending one, into `parameters`; `false`
/// for any other element. Names are relative to `component`, or qualified
/// (`component.variable`) at the system level.
fn read_parameter(
    element: &BytesStart,
    component: Option<&str>,
    pending: &mut Option<String>,
    parameters: &mut Vec<Parameter>,
) -> Result<bool, String> {
    let kind = element.local_name();
    match kind.as_ref() {
        b"Parameter" => *pending = Some(attribute(element, "name")?),
        b"Real" | b"Integer" if pending.is_some() => {
            let name = pending.take().unwrap_or_default();
            let at = match component {
                Some(component) => Port {
                    component: component.into(),
                    variable: name,
                },
                None => Port::parse(&name)
                    .map_err(|_| format!("parameter {name}: expected component.variable"))?,
            };
            let text = attribute(element, "value")?;
            let value = if kind.as_ref() == b"Real" {
                ParameterValue::Real(number(&text, &at.to_string())?)
            } else {
                ParameterValue::Integer(
                    text.trim()
                        .parse()
                        .map_err(|_| format!("{at} = {text}: expected an integer"))?,
                )
            };
            parameters.push(Parameter { at, value });
        }
        other @ (b"Boolean" | b"String" | b"Enumeration" | b"Binary") if pending.is_some() => {
            return Err(format!(
                "parameter {}: {} values are not read",
                pending.take().unwrap_or_default(),
                String::from_utf8_lossy(other)
            ))
        }
        _ => return Ok(false),
    }
    Ok(true)
}

/// The parameters of an `.ssv` text bound to `component` (or to the system).
fn parse_parameter_set(ssv: &str, component: Option<&str>) -> Result<Vec<Parameter>, String> {
    let (mut parameters, mut pending) = (Vec::new(), None);
    let mut reader = quick_xml::Reader::from_str(ssv);
    loop {
        match reader.read_event().map_err(|e| e.to_string())? {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                read_parameter(&e, component, &mut pending, &mut parameters)?;
            }
            _ => {}
        }
    }
    Ok(parameters)
}

/// An `.ssp` file unpacked: its structure and where its FMUs lie.
pub struct SspFile {
    pub structure: SystemStructure,
    folder: tempfile::TempDir,
}

impl SspFile {
    pub fn open(path: &Path) -> Result<SspFile, String> {
        let folder = crate::unpacked(path, "ssp-")?;
        let read = |name: &str| {
            std::fs::read_to_string(folder.path().join(name))
                .map_err(|e| format!("{}: {name}: {e}", path.display()))
        };
        let ssd = read("SystemStructure.ssd")?;
        let structure = SystemStructure::parse(&ssd, &mut |source| read(source))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(SspFile { structure, folder })
    }

    /// The unpacked FMU of each component, in the structure's order.
    pub fn fmu_paths(&self) -> Vec<PathBuf> {
        self.structure
            .components
            .iter()
            .map(|c| self.folder.path().join(&c.source))
            .collect()
    }

    /// Loads every component's FMU, in the structure's order.
    pub fn load_fmus(&self) -> Result<Vec<Fmu>, String> {
        self.structure
            .components
            .iter()
            .zip(self.fmu_paths())
            .map(|(c, path)| Fmu::load(&path).map_err(|e| format!("component {}: {e}", c.name)))
            .collect()
    }

    /// Instantiates `fmus` (from [`SspFile::load_fmus`]), sets the
    /// parameter set in initialization mode at the start time, and couples
    /// them. A parameter naming an unknown variable is refused with its name.
    pub fn system<'fmu>(
        &self,
        fmus: &'fmu [Fmu],
        coupling: Coupling,
    ) -> Result<System<'fmu>, String> {
        let structure = &self.structure;
        let mut components = Vec::with_capacity(fmus.len());
        for (source, fmu) in structure.components.iter().zip(fmus) {
            let call = |e: CallError| format!("component {}: {e}", source.name);
            let slave = fmu.instantiate(&source.name, false).map_err(call)?;
            slave
                .setup_experiment(structure.start_time, None)
                .map_err(call)?;
            slave.enter_initialization_mode().map_err(call)?;
            for parameter in structure
                .parameters
                .iter()
                .filter(|p| p.at.component == source.name)
            {
                let reference = fmu
                    .value_reference(&parameter.at.variable)
                    .map_err(|e| format!("parameter {}: {e}", parameter.at))?;
                match parameter.value {
                    ParameterValue::Real(x) => slave.set_real(&[reference], &[x]),
                    ParameterValue::Integer(i) => slave.set_integer(&[reference], &[i]),
                }
                .map_err(|e| format!("parameter {}: {e}", parameter.at))?;
            }
            slave.exit_initialization_mode().map_err(call)?;
            components.push(Component {
                name: source.name.clone(),
                slave: slave.into(),
            });
        }
        System::new(components, &structure.connections, coupling).map_err(|e| e.to_string())
    }
}
