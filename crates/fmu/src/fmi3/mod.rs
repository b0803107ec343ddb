//! The controller as an FMI 3.0 co-simulation FMU: the same instance as the
//! FMI 2.0 FMU's, behind array variables and the structural parameter `n`.
//!
//! An FMI 3.0 value reference names a whole variable (`q`, `M_hat`); each
//! call is expanded into the FMI 2.0 references of its elements and handed to
//! the one instance, so both FMUs run the same checks and the same law. The
//! FMI 3.0 state is kept here; the instance is kept in the FMI 2.0 state it
//! corresponds to.

pub mod description;

use crate::description::{read_nominal_model, NOMINAL_MODEL_FILE};
use crate::instance::{CallNames, Instance, NominalModel, Snapshot};
use crate::state;
use crate::variables::{array_variables, ArrayVariable, Causality, ScalarType, MAX_DOF};
use ftc_fmi2_export::{MachineState as Fmi2State, Model as _};
use ftc_fmi3_export::{FmiError, MachineState, Model, Session, Snapshots};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The number of joints before a master chooses another in Configuration
/// Mode (an FMU with a packaged nominal model has that model's).
pub const DEFAULT_DOF: usize = 2;
/// The value reference of the independent variable `time`.
pub const TIME_REFERENCE: u32 = 0;
/// The value reference of the structural parameter `n`.
pub const DOF_REFERENCE: u32 = 1;
/// The value reference of the first row of the variable table.
const FIRST_ROW_REFERENCE: u32 = 2;

/// The value reference of row `index` of the variable table, in an FMU that
/// declares arrays.
fn row_reference(index: usize) -> u32 {
    FIRST_ROW_REFERENCE + index as u32
}

/// The value reference of the element with FMI 2.0 reference `element`, in
/// an FMU that declares scalars.
fn element_reference(element: u32) -> u32 {
    FIRST_ROW_REFERENCE + element
}

/// Which FMI 3.0 FMU an instance is: the joints of a packaged nominal model
/// (which fix `n`), and whether its description declares one scalar per
/// element for a fixed `n` (for masters that read FMI 3.0 arrays as
/// scalars) or arrays over `n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Form {
    pub packaged: Option<usize>,
    pub scalars: Option<usize>,
}

impl Form {
    /// Arrays over `n`, with a nominal model of `packaged` joints or none.
    pub fn arrays(packaged: Option<usize>) -> Form {
        Form {
            packaged,
            scalars: None,
        }
    }

    /// Scalars for `n` joints, `n` fixed, without a nominal model.
    pub fn scalars(n: usize) -> Form {
        Form {
            packaged: None,
            scalars: Some(n),
        }
    }

    /// The joints `n` is fixed at, if it is.
    pub fn fixed_dof(self) -> Option<usize> {
        self.packaged.or(self.scalars)
    }
}

/// The value reference of the FMI 3.0 variable `name` in the FMU that
/// declares arrays.
pub fn value_reference(name: &str) -> Option<u32> {
    match name {
        "time" => Some(TIME_REFERENCE),
        "n" => Some(DOF_REFERENCE),
        _ => array_variables()
            .iter()
            .position(|row| row.name == name)
            .map(row_reference),
    }
}

const FMI3_CALLS: CallNames = CallNames {
    exit_initialization: "fmi3ExitInitializationMode",
    do_step: "fmi3DoStep",
    reset: "fmi3Reset",
};

/// What one FMI 3.0 value reference names: elements `first..first + len`
/// (FMI 2.0 references) of row `row` of the table.
#[derive(Clone, Copy)]
struct Slot {
    row: usize,
    first: u32,
    len: u32,
}

/// The variables the FMU declares for the current `n`: one per row of the
/// table (arrays), or one per element (scalars, `n` fixed).
struct Layout {
    rows: Vec<ArrayVariable>,
    slots: Vec<Slot>,
    scalars: bool,
    /// The elements of all rows: the most one call can name.
    elements: usize,
}

impl Layout {
    fn new(n: usize, scalars: bool) -> Layout {
        let rows = array_variables();
        let mut slots = Vec::new();
        let mut next = 0u32;
        for (row, variable) in rows.iter().enumerate() {
            let len = variable.shape.len(n) as u32;
            if scalars {
                slots.extend((next..next + len).map(|first| Slot { row, first, len: 1 }));
            } else {
                slots.push(Slot {
                    row,
                    first: next,
                    len,
                });
            }
            next += len;
        }
        Layout {
            rows,
            slots,
            scalars,
            elements: next as usize,
        }
    }

    fn slot(&self, value_reference: u32) -> Option<(Slot, &ArrayVariable)> {
        let index = value_reference.checked_sub(FIRST_ROW_REFERENCE)? as usize;
        let slot = *self.slots.get(index)?;
        Some((slot, &self.rows[slot.row]))
    }

    /// The declared name of what `value_reference` names (`q`, or `q[2]`).
    fn name(&self, value_reference: u32, n: usize) -> Option<String> {
        let (slot, row) = self.slot(value_reference)?;
        Some(if self.scalars {
            crate::variables::variables(n)
                .swap_remove(slot.first as usize)
                .name
        } else {
            row.name.to_string()
        })
    }
}

pub struct Instance3 {
    inner: Instance,
    state: MachineState,
    layout: Layout,
    /// The FMI 2.0 references of one call's elements, and their derivative
    /// orders: kept, so that a step allocates nothing.
    elements: Vec<u32>,
    orders: Vec<i32>,
}

/// The FMI 2.0 state an FMI 3.0 state corresponds to, which the instance's
/// own rules (what may be set when, what a snapshot holds) are written in.
pub fn fmi2_state(state: MachineState) -> Fmi2State {
    match state {
        MachineState::Instantiated | MachineState::ConfigurationMode => Fmi2State::Instantiated,
        MachineState::InitializationMode => Fmi2State::InitializationMode,
        MachineState::StepMode => Fmi2State::StepComplete,
        MachineState::Terminated => Fmi2State::Terminated,
        MachineState::Error => Fmi2State::Error,
        MachineState::Fatal => Fmi2State::Fatal,
    }
}

/// Everything a rollback restores: the FMI 3.0 state and the instance's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot3 {
    pub state: MachineState,
    pub instance: Snapshot,
}

impl Instance3 {
    fn new(nominal: Option<NominalModel>, form: Form, session: Session) -> Instance3 {
        let n = form.fixed_dof().unwrap_or(DEFAULT_DOF);
        let layout = Layout::new(n, form.scalars.is_some());
        Instance3 {
            inner: Instance::new(n, nominal, session, &FMI3_CALLS),
            state: MachineState::Instantiated,
            elements: Vec::with_capacity(layout.elements),
            orders: Vec::with_capacity(layout.elements),
            layout,
        }
    }

    /// The joints `n` is fixed at: the packaged nominal model's, or those of
    /// a description of scalars.
    fn fixed_dof(&self) -> Option<usize> {
        (self.inner.has_nominal_model() || self.layout.scalars).then(|| self.inner.dof())
    }

    fn set_dof(&mut self, n: usize) {
        self.inner.resize(n);
        self.layout = Layout::new(n, self.layout.scalars);
        self.elements.reserve(self.layout.elements);
        self.orders.reserve(self.layout.elements);
    }

    /// Fills `elements` with the FMI 2.0 references of the table variables
    /// `value_references` refers to, checking each is of `expected` type and
    /// that `values` is their element count.
    fn expand(
        &mut self,
        value_references: &[u32],
        expected: ScalarType,
        values: usize,
    ) -> Result<(), FmiError> {
        if self.state == MachineState::ConfigurationMode {
            if let Some(&vr) = value_references.first() {
                let (name, _) = self.name_and_type(vr)?;
                return Err(FmiError::error(format!(
                    "{name} (value reference {vr}): in Configuration Mode only the structural parameter n can be read or set"
                )));
            }
        }
        let n = self.inner.dof();
        self.elements.clear();
        for &vr in value_references {
            let Some((slot, row)) = self.layout.slot(vr) else {
                if vr == TIME_REFERENCE {
                    return Err(FmiError::error(
                        "time (value reference 0) is the independent variable: it is read as the current time, never set",
                    ));
                }
                let (name, actual) = self.name_and_type(vr)?;
                return Err(FmiError::error(format!(
                    "{name} (value reference {vr}) is {actual}, not {}",
                    expected.fmi3_name()
                )));
            };
            if row.scalar_type != expected {
                let (name, actual) = self.name_and_type(vr)?;
                return Err(FmiError::error(format!(
                    "{name} (value reference {vr}) is {actual}, not {}",
                    expected.fmi3_name()
                )));
            }
            self.elements.extend(slot.first..slot.first + slot.len);
        }
        if self.elements.len() != values {
            return Err(FmiError::error(format!(
                "nValues = {values}: the {} value references name {} values ({} joints)",
                value_references.len(),
                self.elements.len(),
                n
            )));
        }
        Ok(())
    }

    /// `Ok` for a UInt64 access of `values` values: only `n` is UInt64.
    fn check_dof_access(&self, value_references: &[u32], values: usize) -> Result<(), FmiError> {
        if let Some(&vr) = value_references.iter().find(|&&vr| vr != DOF_REFERENCE) {
            let (name, actual) = self.name_and_type(vr)?;
            return Err(FmiError::error(format!(
                "{name} (value reference {vr}) is {actual}, not UInt64"
            )));
        }
        if values != value_references.len() {
            return Err(FmiError::error(format!(
                "nValues = {values}: the {} value references name {} values",
                value_references.len(),
                value_references.len()
            )));
        }
        Ok(())
    }
}

impl Model for Instance3 {
    /// With a nominal model in the resources, `n` is its number of joints
    /// and the token is that of the description written for it.
    fn instantiate(
        token: &str,
        resource_path: Option<&str>,
        session: Session,
    ) -> Result<Self, String> {
        let packaged = match resource_path {
            Some(path) => read_nominal_model(Path::new(path))?,
            None => None,
        };
        let (joints, nominal) = match packaged {
            None => (None, None),
            Some((chain, folder)) => {
                let joints = chain.joints.len();
                (
                    Some(joints),
                    Some(NominalModel::load(&chain, &folder, joints)?),
                )
            }
        };
        let form = description::form_of_token(token, joints).ok_or_else(|| {
            let expected = description::model_description_of(Form::arrays(joints)).1;
            format!(
                "instantiationToken = {token} is not this FMU's ({expected}, or that of its description of scalars for a fixed n)"
            )
        })?;
        Ok(Instance3::new(nominal, form, session))
    }

    fn session(&self) -> &Session {
        self.inner.session()
    }

    fn session_mut(&mut self) -> &mut Session {
        self.inner.session_mut()
    }

    fn state(&self) -> MachineState {
        self.state
    }

    fn set_state(&mut self, state: MachineState) {
        self.state = state;
        self.inner.session_mut().machine = fmi2_state(state);
    }

    fn time(&self) -> f64 {
        self.inner.time()
    }

    fn exit_configuration_mode(&mut self) -> Result<(), FmiError> {
        Ok(())
    }

    fn enter_initialization_mode(&mut self, start_time: f64) -> Result<(), FmiError> {
        self.inner.set_time(start_time);
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.inner.exit_initialization_mode()
    }

    fn reset(&mut self) -> Result<(), FmiError> {
        self.set_dof(self.fixed_dof().unwrap_or(DEFAULT_DOF));
        self.inner.reset()
    }

    fn do_step(&mut self, point: f64, step: f64) -> Result<(), FmiError> {
        self.inner.do_step(point, step)
    }

    fn get_float64(
        &mut self,
        value_references: &[u32],
        values: &mut [f64],
    ) -> Result<(), FmiError> {
        if !value_references.contains(&TIME_REFERENCE) {
            self.expand(value_references, ScalarType::Real, values.len())?;
            return self.inner.get_real(&self.elements, values);
        }
        // The independent variable reads as the current time (masters record
        // it with the outputs); each reference is then read on its own.
        let n = self.inner.dof();
        let count =
            |layout: &Layout, vr: u32| layout.slot(vr).map_or(1, |(slot, _)| slot.len as usize);
        let named: usize = value_references
            .iter()
            .map(|&vr| count(&self.layout, vr))
            .sum();
        if named != values.len() {
            return Err(FmiError::error(format!(
                "nValues = {}: the {} value references name {named} values ({n} joints)",
                values.len(),
                value_references.len()
            )));
        }
        let mut start = 0;
        for &vr in value_references {
            let these = &mut values[start..start + count(&self.layout, vr)];
            start += these.len();
            if vr == TIME_REFERENCE {
                these[0] = self.inner.time();
            } else {
                self.expand(&[vr], ScalarType::Real, these.len())?;
                self.inner.get_real(&self.elements, these)?;
            }
        }
        Ok(())
    }

    fn set_float64(&mut self, value_references: &[u32], values: &[f64]) -> Result<(), FmiError> {
        self.expand(value_references, ScalarType::Real, values.len())?;
        self.inner.set_real(&self.elements, values)
    }

    fn get_int32(&mut self, value_references: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        self.expand(value_references, ScalarType::Integer, values.len())?;
        self.inner.get_integer(&self.elements, values)
    }

    fn set_int32(&mut self, value_references: &[u32], values: &[i32]) -> Result<(), FmiError> {
        self.expand(value_references, ScalarType::Integer, values.len())?;
        self.inner.set_integer(&self.elements, values)
    }

    fn get_uint64(&mut self, value_references: &[u32], values: &mut [u64]) -> Result<(), FmiError> {
        self.check_dof_access(value_references, values.len())?;
        values.fill(self.inner.dof() as u64);
        Ok(())
    }

    fn set_uint64(&mut self, value_references: &[u32], values: &[u64]) -> Result<(), FmiError> {
        self.check_dof_access(value_references, values.len())?;
        let Some(&n) = values.last() else {
            return Ok(());
        };
        if self.state != MachineState::ConfigurationMode {
            return Err(FmiError::error(format!(
                "n is a structural parameter: set it in Configuration Mode (fmi3EnterConfigurationMode right after instantiation or fmi3Reset); the FMU is in {:?}",
                self.state
            )));
        }
        if let Some(&bad) = values.iter().find(|&&n| n == 0 || n > MAX_DOF as u64) {
            return Err(FmiError::error(format!(
                "n = {bad}: the number of joints must be 1 to {MAX_DOF}"
            )));
        }
        if let Some(joints) = self.fixed_dof().filter(|&joints| n != joints as u64) {
            let why = if self.inner.has_nominal_model() {
                format!(
                    "carries a nominal model of {joints} joints (resources/{NOMINAL_MODEL_FILE})"
                )
            } else {
                format!("declares its variables as scalars for {joints} joints")
            };
            return Err(FmiError::error(format!(
                "n = {n}: this FMU {why}; n must be {joints}"
            )));
        }
        if n as usize != self.inner.dof() {
            self.set_dof(n as usize);
        }
        Ok(())
    }

    fn name_and_type(&self, value_reference: u32) -> Result<(String, &'static str), FmiError> {
        match value_reference {
            TIME_REFERENCE => Ok(("time".into(), "Float64")),
            DOF_REFERENCE => Ok(("n".into(), "UInt64")),
            vr => match (self.layout.slot(vr), self.layout.name(vr, self.inner.dof())) {
                (Some((_, row)), Some(name)) => Ok((name, row.scalar_type.fmi3_name())),
                _ => Err(FmiError::error(format!(
                    "value reference {vr} is not a variable of this FMU (valid: 0 to {})",
                    FIRST_ROW_REFERENCE as usize + self.layout.slots.len() - 1
                ))),
            },
        }
    }

    fn get_output_derivatives(
        &mut self,
        value_references: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), FmiError> {
        self.expand(value_references, ScalarType::Real, values.len())?;
        self.orders.clear();
        for (&vr, &order) in value_references.iter().zip(orders) {
            let (slot, row) = self.layout.slot(vr).expect("expand checked the references");
            if row.causality != Causality::Output {
                let (name, _) = self.name_and_type(vr)?;
                return Err(FmiError::error(format!(
                    "{name} (value reference {vr}) is not an output"
                )));
            }
            self.orders
                .extend(std::iter::repeat_n(order, slot.len as usize));
        }
        self.inner
            .get_real_output_derivatives(&self.elements, &self.orders, values)
    }
}

impl Snapshots for Instance3 {
    type Snapshot = Snapshot3;

    fn snapshot(&self) -> Snapshot3 {
        Snapshot3 {
            state: self.state,
            instance: self.inner.snapshot(),
        }
    }

    fn validate(&self, snapshot: &Snapshot3) -> Result<(), FmiError> {
        if fmi2_state(snapshot.state) != snapshot.instance.machine {
            return Err(FmiError::error(format!(
                "FMU state refused: state {:?} does not fit its instance's",
                snapshot.state
            )));
        }
        self.inner.validate(&snapshot.instance)
    }

    fn restore(&mut self, snapshot: &Snapshot3) -> Result<(), FmiError> {
        self.validate(snapshot)?;
        self.inner.restore(&snapshot.instance)?;
        self.state = snapshot.state;
        Ok(())
    }

    fn serialize(snapshot: &Snapshot3) -> Vec<u8> {
        state::serialize3(snapshot)
    }

    fn deserialize(bytes: &[u8]) -> Result<Snapshot3, FmiError> {
        state::deserialize3(bytes)
    }
}
