//! FMUs coupled by connections, stepped as a master steps them: in Jacobi
//! order (read every connected output, set every connected input, step every
//! FMU) or in Gauss-Seidel order (one FMU after the other, each input read from
//! its producer just before the consumer steps; where the producer's output
//! depends directly on its own inputs, those are brought up to date first).

use crate::{CallError, Fmu, Slave};
use fmi_schema::fmi2::{Causality, ScalarVariableElement};
use std::collections::BTreeSet;
use std::fmt;

/// A variable of a named component: `component.variable`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Port {
    pub component: String,
    pub variable: String,
}

impl Port {
    /// `component.variable`, split at the first dot.
    pub fn parse(text: &str) -> Result<Port, String> {
        let (component, variable) = text
            .split_once('.')
            .ok_or_else(|| format!("'{text}': expected component.variable"))?;
        Ok(Port {
            component: component.into(),
            variable: variable.into(),
        })
    }
}

impl fmt::Display for Port {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.component, self.variable)
    }
}

/// An output feeding an input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    pub from: Port,
    pub to: Port,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coupling {
    Jacobi,
    GaussSeidel,
}

/// A named instance in a system.
pub struct Component<'fmu> {
    pub name: String,
    pub slave: Slave<'fmu>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
}

#[derive(Debug, Clone, Copy)]
enum Value {
    Real(f64),
    Integer(i32),
}

#[derive(Debug, Clone)]
struct Link {
    from: usize,
    from_vr: u32,
    to: usize,
    to_vr: u32,
    kind: Kind,
    /// The links into `from` whose inputs `from_vr` depends on directly.
    feeds: Vec<usize>,
}

/// Components and the links between them, stepped in one coupling order.
pub struct System<'fmu> {
    components: Vec<Component<'fmu>>,
    links: Vec<Link>,
    coupling: Coupling,
    /// The outputs a Jacobi exchange read, one per link.
    values: Vec<Value>,
}

#[derive(Debug)]
pub enum SystemError {
    Build(String),
    Call { component: String, error: CallError },
}

impl fmt::Display for SystemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SystemError::Build(reason) => f.write_str(reason),
            SystemError::Call { component, error } => write!(f, "{component}: {error}"),
        }
    }
}

impl std::error::Error for SystemError {}

fn variable_of<'a>(
    fmu: &'a Fmu,
    port: &Port,
) -> Result<&'a fmi_schema::fmi2::ScalarVariable, SystemError> {
    fmu.description()
        .model_variables
        .variables
        .iter()
        .find(|v| v.name == port.variable)
        .ok_or_else(|| {
            SystemError::Build(format!(
                "connection {port}: component {} has no variable {}",
                port.component, port.variable
            ))
        })
}

fn kind_of(port: &Port, variable: &fmi_schema::fmi2::ScalarVariable) -> Result<Kind, SystemError> {
    match variable.elem {
        ScalarVariableElement::Real(_) => Ok(Kind::Real),
        ScalarVariableElement::Integer(_) => Ok(Kind::Integer),
        _ => Err(SystemError::Build(format!(
            "connection {port}: only Real and Integer variables are connected"
        ))),
    }
}

impl<'fmu> System<'fmu> {
    /// Checks every connection (components and variables exist, an output
    /// feeds an input of the same type, no input is fed twice) and, for
    /// Gauss-Seidel order, that no loop of direct feedthrough exists.
    pub fn new(
        components: Vec<Component<'fmu>>,
        connections: &[Connection],
        coupling: Coupling,
    ) -> Result<Self, SystemError> {
        let index_of = |port: &Port| {
            components
                .iter()
                .position(|c| c.name == port.component)
                .ok_or_else(|| {
                    let known: Vec<&str> = components.iter().map(|c| c.name.as_str()).collect();
                    SystemError::Build(format!(
                        "connection {port}: no component {} (the system has {})",
                        port.component,
                        known.join(", ")
                    ))
                })
        };
        let mut links = Vec::with_capacity(connections.len());
        for connection in connections {
            let (from, to) = (index_of(&connection.from)?, index_of(&connection.to)?);
            let source = variable_of(components[from].slave.fmu(), &connection.from)?;
            let target = variable_of(components[to].slave.fmu(), &connection.to)?;
            if source.causality != Causality::Output {
                return Err(SystemError::Build(format!(
                    "connection {} -> {}: {} is not an output",
                    connection.from, connection.to, connection.from
                )));
            }
            if target.causality != Causality::Input {
                return Err(SystemError::Build(format!(
                    "connection {} -> {}: {} is not an input",
                    connection.from, connection.to, connection.to
                )));
            }
            let (source_kind, target_kind) = (
                kind_of(&connection.from, source)?,
                kind_of(&connection.to, target)?,
            );
            if source_kind != target_kind {
                return Err(SystemError::Build(format!(
                    "connection {} -> {}: {:?} output into {:?} input",
                    connection.from, connection.to, source_kind, target_kind
                )));
            }
            if let Some(other) = links
                .iter()
                .zip(connections)
                .find(|(l, _): &(&Link, _)| l.to == to && l.to_vr == target.value_reference)
            {
                return Err(SystemError::Build(format!(
                    "input {} is fed twice: by {} and by {}",
                    connection.to, other.1.from, connection.from
                )));
            }
            links.push(Link {
                from,
                from_vr: source.value_reference,
                to,
                to_vr: target.value_reference,
                kind: source_kind,
                feeds: Vec::new(),
            });
        }
        for k in 0..links.len() {
            let (from, from_vr) = (links[k].from, links[k].from_vr);
            let depends_on = components[from].slave.fmu().direct_inputs_of(from_vr);
            links[k].feeds = (0..links.len())
                .filter(|&j| {
                    links[j].to == from
                        && depends_on
                            .as_ref()
                            .is_none_or(|inputs| inputs.contains(&links[j].to_vr))
                })
                .collect();
        }
        if coupling == Coupling::GaussSeidel {
            if let Some(cycle) = feedthrough_cycle(&links) {
                let names: Vec<String> = cycle
                    .iter()
                    .map(|&k| format!("{} -> {}", connections[k].from, connections[k].to))
                    .collect();
                return Err(SystemError::Build(format!(
                    "a loop of direct feedthrough cannot be ordered: {}",
                    names.join(", ")
                )));
            }
        }
        Ok(System {
            components,
            links,
            coupling,
            values: Vec::new(),
        })
    }

    pub fn component(&self, name: &str) -> Option<&Slave<'fmu>> {
        self.components
            .iter()
            .find(|c| c.name == name)
            .map(|c| &c.slave)
    }

    pub fn components(&self) -> &[Component<'fmu>] {
        &self.components
    }

    fn call<T>(&self, component: usize, result: Result<T, CallError>) -> Result<T, SystemError> {
        result.map_err(|error| SystemError::Call {
            component: self.components[component].name.clone(),
            error,
        })
    }

    fn read(&self, link: &Link) -> Result<Value, SystemError> {
        let source = &self.components[link.from].slave;
        let vr = [link.from_vr];
        Ok(match link.kind {
            Kind::Real => {
                let mut value = [0.0];
                self.call(link.from, source.get_real(&vr, &mut value))?;
                Value::Real(value[0])
            }
            Kind::Integer => {
                let mut value = [0];
                self.call(link.from, source.get_integer(&vr, &mut value))?;
                Value::Integer(value[0])
            }
        })
    }

    fn write(&self, link: &Link, value: Value) -> Result<(), SystemError> {
        let target = &self.components[link.to].slave;
        let vr = [link.to_vr];
        let result = match value {
            Value::Real(x) => target.set_real(&vr, &[x]),
            Value::Integer(i) => target.set_integer(&vr, &[i]),
        };
        self.call(link.to, result).map(|_| ())
    }

    fn transfer(&self, link: &Link) -> Result<(), SystemError> {
        self.write(link, self.read(link)?)
    }

    /// Sets the input of link `k` from its producer's output, after bringing
    /// the producer's inputs that output depends on up to date.
    fn refresh(&self, k: usize) -> Result<(), SystemError> {
        for &j in &self.links[k].feeds {
            self.refresh(j)?;
        }
        self.transfer(&self.links[k])
    }

    /// Every connected input from its producer's current output, without
    /// stepping: what the system looks like at a communication point.
    pub fn exchange(&mut self) -> Result<(), SystemError> {
        match self.coupling {
            Coupling::Jacobi => self.jacobi_exchange(),
            Coupling::GaussSeidel => (0..self.links.len()).try_for_each(|k| self.refresh(k)),
        }
    }

    fn jacobi_exchange(&mut self) -> Result<(), SystemError> {
        let mut values = std::mem::take(&mut self.values);
        values.clear();
        let outcome = (|| {
            for link in &self.links {
                values.push(self.read(link)?);
            }
            for (link, &value) in self.links.iter().zip(&values) {
                self.write(link, value)?;
            }
            Ok(())
        })();
        self.values = values;
        outcome
    }

    /// One communication step from `t` to `t + h`. Inputs not connected keep
    /// what the caller set.
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), SystemError> {
        match self.coupling {
            Coupling::Jacobi => {
                self.jacobi_exchange()?;
                for (index, component) in self.components.iter().enumerate() {
                    self.call(index, component.slave.do_step(t, h))?;
                }
            }
            Coupling::GaussSeidel => {
                for index in 0..self.components.len() {
                    for k in 0..self.links.len() {
                        if self.links[k].to == index {
                            self.refresh(k)?;
                        }
                    }
                    self.call(index, self.components[index].slave.do_step(t, h))?;
                }
            }
        }
        Ok(())
    }
}

/// A loop among the links of direct feedthrough, if there is one: link `k`
/// waits on each link in its `feeds`.
fn feedthrough_cycle(links: &[Link]) -> Option<Vec<usize>> {
    fn visit(
        k: usize,
        links: &[Link],
        done: &mut BTreeSet<usize>,
        path: &mut Vec<usize>,
    ) -> Option<Vec<usize>> {
        if let Some(start) = path.iter().position(|&p| p == k) {
            return Some(path[start..].to_vec());
        }
        if done.contains(&k) {
            return None;
        }
        path.push(k);
        for &j in &links[k].feeds {
            if let Some(cycle) = visit(j, links, done, path) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(k);
        None
    }
    let mut done = BTreeSet::new();
    (0..links.len()).find_map(|k| visit(k, links, &mut done, &mut Vec::new()))
}
