//! FMUs coupled by connections, stepped as a master steps them: in Jacobi
//! order (read every connected output, set every connected input, step every
//! FMU), in Gauss-Seidel order (one FMU after the other, each input read from
//! its producer just before the consumer steps; where the producer's output
//! depends directly on its own inputs, those are brought up to date first), or
//! in dependency order (every input set as Gauss-Seidel sets it, then every FMU
//! stepped from the same point). Under first-order hold a Real output that
//! has a first derivative feeding an input that interpolates carries the
//! derivative along, so that the input ramps over the step.

use crate::fmi3::Elements;
use crate::{CallError, LogRecord, Slave};
use fmi_schema::fmi2::{Causality, ScalarVariableElement};
use ftc_fmi2::Status;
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
    /// At each communication point the inputs are set in dependency order (an
    /// output with direct feedthrough is read after the inputs it depends on
    /// have their new values), then every FMU steps: OMSimulator's weakly
    /// coupled master.
    DependencyOrder,
}

/// A named instance in a system.
pub struct Component<'fmu> {
    pub name: String,
    pub slave: Member<'fmu>,
}

/// A component's instance: an FMI 2.0 one, or an FMI 3.0 one seen element by
/// element (its arrays' elements named `name[i]`, as FMI 2.0 names them).
pub enum Member<'fmu> {
    Fmi2(Slave<'fmu>),
    Fmi3(Elements<'fmu>),
}

impl<'fmu> From<Slave<'fmu>> for Member<'fmu> {
    fn from(slave: Slave<'fmu>) -> Self {
        Member::Fmi2(slave)
    }
}

impl<'fmu> From<Elements<'fmu>> for Member<'fmu> {
    fn from(elements: Elements<'fmu>) -> Self {
        Member::Fmi3(elements)
    }
}

/// A scalar a connection reaches: its reference, whether it is an input or
/// an output, and its type.
struct Scalar {
    value_reference: u32,
    input: bool,
    output: bool,
    kind: Kind,
}

impl<'fmu> Member<'fmu> {
    /// Everything the FMU has logged so far.
    pub fn log(&self) -> Vec<LogRecord> {
        match self {
            Member::Fmi2(slave) => slave.log(),
            Member::Fmi3(elements) => elements.slave().log(),
        }
    }

    fn scalar(&self, port: &Port) -> Result<Scalar, SystemError> {
        let missing = || {
            SystemError::Build(format!(
                "connection {port}: component {} has no variable {}",
                port.component, port.variable
            ))
        };
        let unconnectable = || {
            SystemError::Build(format!(
                "connection {port}: only Real and Integer variables are connected"
            ))
        };
        match self {
            Member::Fmi2(slave) => {
                let variable = slave
                    .fmu()
                    .description()
                    .model_variables
                    .variables
                    .iter()
                    .find(|v| v.name == port.variable)
                    .ok_or_else(missing)?;
                Ok(Scalar {
                    value_reference: variable.value_reference,
                    input: variable.causality == Causality::Input,
                    output: variable.causality == Causality::Output,
                    kind: match variable.elem {
                        ScalarVariableElement::Real(_) => Kind::Real,
                        ScalarVariableElement::Integer(_) => Kind::Integer,
                        _ => return Err(unconnectable()),
                    },
                })
            }
            Member::Fmi3(elements) => {
                let (value_reference, type_name, causality) =
                    elements.element(&port.variable).ok_or_else(missing)?;
                Ok(Scalar {
                    value_reference,
                    input: causality == "input",
                    output: causality == "output",
                    kind: match type_name {
                        "Float64" => Kind::Real,
                        "Int32" => Kind::Integer,
                        _ => return Err(unconnectable()),
                    },
                })
            }
        }
    }

    /// The references of the inputs output `value_reference` depends on
    /// directly, as the description says (`None`: all of them).
    pub fn direct_inputs_of(&self, value_reference: u32) -> Option<Vec<u32>> {
        match self {
            Member::Fmi2(slave) => slave.fmu().direct_inputs_of(value_reference),
            Member::Fmi3(elements) => elements.direct_inputs_of(value_reference),
        }
    }

    /// The reference of scalar `name` (an element of an FMI 3.0 array: `q[1]`).
    pub fn value_reference(&self, name: &str) -> Result<u32, String> {
        match self {
            Member::Fmi2(slave) => slave.fmu().value_reference(name),
            Member::Fmi3(elements) => elements
                .element(name)
                .map(|(vr, _, _)| vr)
                .ok_or_else(|| format!("the FMU has no variable {name}")),
        }
    }

    /// The references of `base[1]` to `base[n]`.
    pub fn element_references(&self, base: &str, n: usize) -> Result<Vec<u32>, String> {
        (1..=n)
            .map(|i| self.value_reference(&format!("{base}[{i}]")))
            .collect()
    }

    pub fn get_real(&self, vr: &[u32], values: &mut [f64]) -> Result<Status, CallError> {
        match self {
            Member::Fmi2(slave) => slave.get_real(vr, values),
            Member::Fmi3(elements) => elements.get_real(vr, values),
        }
    }

    pub fn set_real(&self, vr: &[u32], values: &[f64]) -> Result<Status, CallError> {
        match self {
            Member::Fmi2(slave) => slave.set_real(vr, values),
            Member::Fmi3(elements) => elements.set_real(vr, values),
        }
    }

    pub fn get_integer(&self, vr: &[u32], values: &mut [i32]) -> Result<Status, CallError> {
        match self {
            Member::Fmi2(slave) => slave.get_integer(vr, values),
            Member::Fmi3(elements) => elements.get_integer(vr, values),
        }
    }

    pub fn set_integer(&self, vr: &[u32], values: &[i32]) -> Result<Status, CallError> {
        match self {
            Member::Fmi2(slave) => slave.set_integer(vr, values),
            Member::Fmi3(elements) => elements.set_integer(vr, values),
        }
    }

    pub fn do_step(&self, t: f64, h: f64) -> Result<Status, CallError> {
        match self {
            Member::Fmi2(slave) => slave.do_step(t, h),
            Member::Fmi3(elements) => elements.slave().do_step(t, h),
        }
    }

    /// Whether its outputs have first derivatives (`maxOutputDerivativeOrder`
    /// at least 1) and whether its inputs take them (`canInterpolateInputs`);
    /// an FMI 3.0 member's are not passed on by this master.
    fn ramp_capabilities(&self) -> (bool, bool) {
        match self {
            Member::Fmi2(slave) => {
                slave
                    .fmu()
                    .description()
                    .co_simulation
                    .as_ref()
                    .map_or((false, false), |cs| {
                        (
                            cs.max_output_derivative_order.unwrap_or(0) >= 1,
                            cs.can_interpolate_inputs.unwrap_or(false),
                        )
                    })
            }
            Member::Fmi3(_) => (false, false),
        }
    }

    fn get_rate(&self, vr: u32) -> Result<f64, CallError> {
        let mut rate = [0.0];
        if let Member::Fmi2(slave) = self {
            slave.get_real_output_derivatives(&[vr], &[1], &mut rate)?;
        }
        Ok(rate[0])
    }

    fn set_rate(&self, vr: u32, rate: f64) -> Result<(), CallError> {
        if let Member::Fmi2(slave) = self {
            slave.set_real_input_derivatives(&[vr], &[1], &[rate])?;
        }
        Ok(())
    }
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
    /// Whether the output's first derivative is passed on with it.
    ramps: bool,
}

/// Components and the links between them, stepped in one coupling order.
pub struct System<'fmu> {
    components: Vec<Component<'fmu>>,
    links: Vec<Link>,
    coupling: Coupling,
    /// A Jacobi exchange's calls: each component's Real outputs read in one
    /// call, its Real inputs set in one.
    reads: Vec<Batch>,
    writes: Vec<Batch>,
    /// The outputs a Jacobi exchange read: one per link, and one per
    /// Integer link; the values of one call.
    reals: Vec<f64>,
    integers: Vec<Value>,
    batch_values: Vec<f64>,
    /// The derivatives a Jacobi exchange read, one per link (0 where it
    /// does not ramp).
    rates: Vec<f64>,
    /// What a Gauss-Seidel step read of each ramped output before its
    /// producer stepped.
    ramp_starts: Vec<f64>,
}

/// The Real links one call reads from (or writes to) one component.
struct Batch {
    component: usize,
    references: Vec<u32>,
    links: Vec<usize>,
}

/// The Real links by component: at `from` for reads, at `to` for writes,
/// in the order of their value references (an FMU copies a run of
/// consecutive references at once).
fn batches(links: &[Link], components: usize, reading: bool) -> Vec<Batch> {
    (0..components)
        .map(|component| {
            let mut ends: Vec<(u32, usize)> = links
                .iter()
                .enumerate()
                .filter(|(_, link)| link.kind == Kind::Real)
                .filter_map(|(k, link)| match reading {
                    true => (link.from == component).then_some((link.from_vr, k)),
                    false => (link.to == component).then_some((link.to_vr, k)),
                })
                .collect();
            ends.sort_unstable();
            let (references, links): (Vec<u32>, Vec<usize>) = ends.into_iter().unzip();
            Batch {
                component,
                references,
                links,
            }
        })
        .filter(|batch| !batch.links.is_empty())
        .collect()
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
            let source = components[from].slave.scalar(&connection.from)?;
            let target = components[to].slave.scalar(&connection.to)?;
            if !source.output {
                return Err(SystemError::Build(format!(
                    "connection {} -> {}: {} is not an output",
                    connection.from, connection.to, connection.from
                )));
            }
            if !target.input {
                return Err(SystemError::Build(format!(
                    "connection {} -> {}: {} is not an input",
                    connection.from, connection.to, connection.to
                )));
            }
            let (source_kind, target_kind) = (source.kind, target.kind);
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
                ramps: false,
            });
        }
        for k in 0..links.len() {
            let (from, from_vr) = (links[k].from, links[k].from_vr);
            let depends_on = components[from].slave.direct_inputs_of(from_vr);
            links[k].feeds = (0..links.len())
                .filter(|&j| {
                    links[j].to == from
                        && depends_on
                            .as_ref()
                            .is_none_or(|inputs| inputs.contains(&links[j].to_vr))
                })
                .collect();
        }
        if coupling != Coupling::Jacobi {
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
            reads: batches(&links, components.len(), true),
            writes: batches(&links, components.len(), false),
            components,
            links,
            coupling,
            reals: Vec::new(),
            integers: Vec::new(),
            batch_values: Vec::new(),
            rates: Vec::new(),
            ramp_starts: Vec::new(),
        })
    }

    /// First-order hold: every Real link whose output has a first derivative
    /// and whose input interpolates carries the derivative from now on. How
    /// many links do.
    pub fn hold_first_order(&mut self) -> usize {
        for link in &mut self.links {
            let (derivatives, _) = self.components[link.from].slave.ramp_capabilities();
            let (_, interpolates) = self.components[link.to].slave.ramp_capabilities();
            link.ramps = link.kind == Kind::Real && derivatives && interpolates;
        }
        self.links.iter().filter(|link| link.ramps).count()
    }

    pub fn component(&self, name: &str) -> Option<&Member<'fmu>> {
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
        self.write(link, self.read(link)?)?;
        if link.ramps {
            self.pass_rate(link, self.read_rate(link)?)?;
        }
        Ok(())
    }

    fn read_rate(&self, link: &Link) -> Result<f64, SystemError> {
        let source = &self.components[link.from].slave;
        self.call(link.from, source.get_rate(link.from_vr))
    }

    fn pass_rate(&self, link: &Link, rate: f64) -> Result<(), SystemError> {
        let target = &self.components[link.to].slave;
        self.call(link.to, target.set_rate(link.to_vr, rate))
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
            Coupling::GaussSeidel | Coupling::DependencyOrder => {
                (0..self.links.len()).try_for_each(|k| self.refresh(k))
            }
        }
    }

    fn jacobi_exchange(&mut self) -> Result<(), SystemError> {
        let mut reals = std::mem::take(&mut self.reals);
        let mut integers = std::mem::take(&mut self.integers);
        let mut batch_values = std::mem::take(&mut self.batch_values);
        let mut rates = std::mem::take(&mut self.rates);
        reals.resize(self.links.len(), 0.0);
        rates.resize(self.links.len(), 0.0);
        integers.clear();
        let integer_links = || self.links.iter().filter(|link| link.kind == Kind::Integer);
        let outcome = (|| {
            for batch in &self.reads {
                batch_values.resize(batch.references.len(), 0.0);
                let source = &self.components[batch.component].slave;
                let read = source.get_real(&batch.references, &mut batch_values);
                self.call(batch.component, read)?;
                for (&k, &x) in batch.links.iter().zip(&batch_values) {
                    reals[k] = x;
                }
            }
            for link in integer_links() {
                integers.push(self.read(link)?);
            }
            for (link, rate) in self.links.iter().zip(rates.iter_mut()) {
                if link.ramps {
                    *rate = self.read_rate(link)?;
                }
            }
            for batch in &self.writes {
                batch_values.clear();
                batch_values.extend(batch.links.iter().map(|&k| reals[k]));
                let target = &self.components[batch.component].slave;
                let written = target.set_real(&batch.references, &batch_values);
                self.call(batch.component, written)?;
            }
            for (link, &value) in integer_links().zip(&integers) {
                self.write(link, value)?;
            }
            for (link, &rate) in self.links.iter().zip(&rates) {
                if link.ramps {
                    self.pass_rate(link, rate)?;
                }
            }
            Ok(())
        })();
        self.reals = reals;
        self.integers = integers;
        self.batch_values = batch_values;
        self.rates = rates;
        outcome
    }

    /// One communication step from `t` to `t + h`. Inputs not connected keep
    /// what the caller set.
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), SystemError> {
        match self.coupling {
            Coupling::Jacobi | Coupling::DependencyOrder => {
                self.exchange()?;
                for (index, component) in self.components.iter().enumerate() {
                    self.call(index, component.slave.do_step(t, h))?;
                }
            }
            Coupling::GaussSeidel => {
                let mut starts = std::mem::take(&mut self.ramp_starts);
                starts.resize(self.links.len(), 0.0);
                let outcome = self.gauss_seidel_step(t, h, &mut starts);
                self.ramp_starts = starts;
                outcome?;
            }
        }
        Ok(())
    }

    /// One component after the other. An input that ramps from a component
    /// stepped before it starts from that output's value at `t`, read before
    /// its producer stepped, with the derivative the producer gives after
    /// its step: the line from `t` to `t + h`.
    fn gauss_seidel_step(&self, t: f64, h: f64, starts: &mut [f64]) -> Result<(), SystemError> {
        for index in 0..self.components.len() {
            for (k, link) in self.links.iter().enumerate() {
                if link.to != index {
                    continue;
                }
                if link.ramps && link.from < index {
                    self.write(link, Value::Real(starts[k]))?;
                    self.pass_rate(link, self.read_rate(link)?)?;
                } else {
                    self.refresh(k)?;
                }
            }
            for (link, start) in self.links.iter().zip(starts.iter_mut()) {
                if link.ramps && link.from == index && link.to > index {
                    if let Value::Real(value) = self.read(link)? {
                        *start = value;
                    }
                }
            }
            self.call(index, self.components[index].slave.do_step(t, h))?;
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
