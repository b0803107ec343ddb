//! Getting and setting variables by value reference.
//!
//! Every call is checked in full: the reference exists, has the type of the
//! call, may be set in this state, and the value keeps its rule; a set is all or
//! nothing. Two runs that masters make every step have a fast path with the
//! same checks done in bulk: `fmi2SetReal` of the inputs' consecutive references
//! (one checked copy into the input store) and `fmi2GetReal` of the torques
//! `v[1..n]` in order (one copy). The variable table gives both runs
//! consecutive references; an instance finds that out once, at instantiation.

use super::*;

/// The start value of the flat input `index` for `n` joints: 0, but the
/// identity for `M_hat`.
pub fn default_input(n: usize, index: usize) -> f64 {
    let m_hat = InputKind::MHat.offset(n);
    match index.checked_sub(m_hat) {
        Some(k) if k % n == k / n => 1.0,
        _ => 0.0,
    }
}

pub(super) const NOT_AN_INPUT: u32 = u32::MAX;

/// `Some(r)` if input store entry `k` has value reference `r + k` for every `k`.
pub(super) fn contiguous_inputs(input_index: &[u32]) -> Option<u32> {
    let first = input_index.iter().position(|&i| i == 0)? as u32;
    let inputs = input_index.iter().filter(|&&i| i != NOT_AN_INPUT).count();
    (0..inputs as u32)
        .all(|k| input_index.get((first + k) as usize) == Some(&k))
        .then_some(first)
}

/// The range of a store of `len` values that `value_references` address, if
/// they are consecutive and the store's entry 0 has reference `first_of_store`.
fn consecutive_run(
    value_references: &[u32],
    first_of_store: u32,
    len: usize,
) -> Option<std::ops::Range<usize>> {
    let (&first, count) = (value_references.first()?, value_references.len());
    let start = first.checked_sub(first_of_store)? as usize;
    let end = start.checked_add(count).filter(|&end| end <= len)?;
    // Within the store, so `first + k` does not overflow. Folded without an
    // early exit, so that the check runs in SIMD lanes.
    let consecutive = value_references
        .iter()
        .zip(first..)
        .fold(true, |consecutive, (&vr, expected)| {
            consecutive & (vr == expected)
        });
    consecutive.then_some(start..end)
}

/// The value reference of `v[1]` when those of `v[1..n]` are consecutive.
pub(super) fn consecutive_torques(variables: &[Variable], n: usize) -> Option<u32> {
    let first = variables
        .iter()
        .position(|v| v.location == Location::Output(OutputKind::Torque, 0))?;
    (0..n)
        .all(|i| {
            variables
                .get(first + i)
                .is_some_and(|v| v.location == Location::Output(OutputKind::Torque, i))
        })
        .then_some(first as u32)
}

pub(super) fn input_count(n: usize) -> usize {
    InputKind::MHat.offset(n) + InputKind::MHat.len(n)
}

/// What the hot paths need of a variable, packed (the full [`Variable`] is read
/// only to word error messages).
#[derive(Debug, Clone, Copy)]
pub(super) struct PackedVariable {
    pub(super) scalar_type: ScalarType,
    pub(super) causality: Causality,
    pub(super) location: Location,
}

impl Instance {
    fn unknown(&self, value_reference: u32) -> FmiError {
        FmiError::unknown_reference(value_reference, self.variables.len())
    }

    fn variable(&self, value_reference: u32) -> Result<&Variable, FmiError> {
        self.variables
            .get(value_reference as usize)
            .ok_or_else(|| self.unknown(value_reference))
    }

    #[inline]
    fn typed_access(
        &self,
        value_reference: u32,
        expected: ScalarType,
    ) -> Result<PackedVariable, FmiError> {
        match self.access.get(value_reference as usize) {
            Some(access) if access.scalar_type == expected => Ok(*access),
            _ => Err(self.type_refusal(value_reference, expected)),
        }
    }

    #[cold]
    fn type_refusal(&self, value_reference: u32, expected: ScalarType) -> FmiError {
        match self.access.get(value_reference as usize) {
            None => self.unknown(value_reference),
            Some(access) => FmiError::error(format!(
                "{} (value reference {value_reference}) is {:?}, not {expected:?}",
                self.variables[value_reference as usize].name, access.scalar_type
            )),
        }
    }

    /// The torque output now: the law's, or `v_start` before the law is built.
    fn torque(&self) -> &[f64] {
        self.controller
            .as_ref()
            .map_or(&self.v_start, |c| c.torque())
    }

    // Inlined into the getters' loops: returned by value from a call, the
    // `Value` makes a round trip through memory for every reference.
    #[inline(always)]
    fn read(&self, location: Location) -> Value {
        match location {
            Location::Parameter(field) => crate::parameters::get(&self.parameters, field),
            Location::TorqueStart(i) => Value::Real(self.v_start[i]),
            Location::TorqueLimit(i) => Value::Real(self.torque_limits[i]),
            Location::Output(OutputKind::Saturated, _) => Value::Real(
                self.controller
                    .as_ref()
                    .map_or(0.0, |c| c.report().saturated as f64),
            ),
            Location::Output(OutputKind::AccelerationInForce, _) => Value::Real(
                self.controller
                    .as_ref()
                    .map_or(0.0, |c| f64::from(c.acceleration_taken().code())),
            ),
            Location::Output(OutputKind::TorqueOutputInForce, _) => {
                Value::Real(self.controller.as_ref().map_or(0.0, |c| {
                    f64::from(crate::parameters::torque_output_code(
                        c.torque_output_in_force(),
                    ))
                }))
            }
            Location::Input(index) => Value::Real(self.inputs[index]),
            Location::Mu => Value::Real(self.parameters.mu()),
            Location::Rho => Value::Real(self.parameters.rho()),
            Location::Output(OutputKind::Torque, i) => Value::Real(self.torque()[i]),
            Location::Output(kind, i) => Value::Real(match &self.controller {
                None => 0.0,
                Some(controller) => {
                    let report = controller.report();
                    match kind {
                        OutputKind::Error => report.e[i],
                        OutputKind::SlidingVariable => report.s[i],
                        OutputKind::ErrorNorm => report.e_norm,
                        OutputKind::Kappa => report.kappa,
                        OutputKind::Torque
                        | OutputKind::Saturated
                        | OutputKind::AccelerationInForce
                        | OutputKind::TorqueOutputInForce => unreachable!("read above"),
                        OutputKind::AccelerationUsed
                        | OutputKind::DesiredVelocityUsed
                        | OutputKind::DesiredAccelerationUsed
                        | OutputKind::DesiredJerkUsed => {
                            let block = kind.used_block().expect("a *_used output");
                            self.used[block * self.n + i]
                        }
                    }
                }
            }),
        }
    }

    /// Reads each reference in turn; at the first bad one it stops with an error
    /// (the standard leaves `values` undefined then).
    fn get_values<T>(
        &self,
        expected: ScalarType,
        value_references: &[u32],
        values: &mut [T],
        typed: impl Fn(Value) -> Option<T>,
    ) -> Result<(), FmiError> {
        for (&vr, value) in value_references.iter().zip(values.iter_mut()) {
            let access = self.typed_access(vr, expected)?;
            if let Some(x) = typed(self.read(access.location)) {
                *value = x;
            }
        }
        Ok(())
    }

    pub fn get_real(&self, value_references: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        // Most masters read the n torques, in order, every step: that is one copy.
        if let Some(joints) = self
            .first_torque_reference
            .and_then(|first| consecutive_run(value_references, first, self.n))
        {
            values.copy_from_slice(&self.torque()[joints]);
            return Ok(());
        }
        self.get_values(ScalarType::Real, value_references, values, |v| match v {
            Value::Real(x) => Some(x),
            Value::Integer(_) => None,
        })
    }

    pub fn get_integer(
        &self,
        value_references: &[u32],
        values: &mut [i32],
    ) -> Result<(), FmiError> {
        self.get_values(ScalarType::Integer, value_references, values, |v| match v {
            Value::Integer(i) => Some(i),
            Value::Real(_) => None,
        })
    }

    /// The name and the type of the variable `value_reference` refers to.
    pub fn name_and_type(&self, value_reference: u32) -> Result<(String, &'static str), FmiError> {
        let variable = self.variable(value_reference)?;
        Ok((variable.name.clone(), variable.scalar_type.fmi2_name()))
    }

    fn check_settable(&self, value_reference: u32, access: PackedVariable) -> Result<(), FmiError> {
        let name = || &self.variables[value_reference as usize].name;
        match access.causality {
            Causality::Output => Err(FmiError::error(format!(
                "{} is an output: it cannot be set",
                name()
            ))),
            Causality::CalculatedParameter => Err(FmiError::error(format!(
                "{} is a calculated parameter: it cannot be set",
                name()
            ))),
            Causality::Parameter
                if !matches!(
                    self.session.machine,
                    MachineState::Instantiated | MachineState::InitializationMode
                ) =>
            {
                Err(FmiError::error(format!(
                    "{} is a fixed parameter: set it before {} (or after {})",
                    name(),
                    self.calls.exit_initialization,
                    self.calls.reset
                )))
            }
            Causality::Parameter | Causality::Input => Ok(()),
        }
    }

    /// All or nothing: every value is checked before any is stored.
    /// `value_at(k)` is the value for `value_references[k]`.
    fn set_values(
        &mut self,
        value_references: &[u32],
        value_at: impl Fn(usize) -> Value,
        expected: ScalarType,
    ) -> Result<(), FmiError> {
        let mut sets_parameters = false;
        for (k, &vr) in value_references.iter().enumerate() {
            let access = self.typed_access(vr, expected)?;
            self.check_settable(vr, access)?;
            match (access.location, value_at(k)) {
                (Location::Parameter(_), _) => sets_parameters = true,
                (Location::TorqueLimit(_), Value::Real(x)) if x < 0.0 => {
                    return Err(FmiError::error(format!(
                        "{} = {x}: must be >= 0 (0: no limit)",
                        self.variables[vr as usize].name
                    )))
                }
                (_, Value::Real(x)) if !x.is_finite() => {
                    return Err(FmiError::error(format!(
                        "{} = {x}: must be a finite number",
                        self.variables[vr as usize].name
                    )))
                }
                _ => {}
            }
        }
        if sets_parameters {
            let mut parameters = self.parameters.clone();
            for (k, &vr) in value_references.iter().enumerate() {
                if let Location::Parameter(field) = self.access[vr as usize].location {
                    crate::parameters::set(&mut parameters, field, value_at(k))
                        .map_err(|e| FmiError::error(e.to_string()))?;
                }
            }
            if parameters.estimation.nominal == NominalSource::Packaged && self.nominal.is_none() {
                return Err(FmiError::error(
                    "inertia_estimate = 2: this FMU has no nominal model packaged in it \
                     (write one with finite-time-controller package --urdf FILE --joints ...); \
                     use 1 to give M_hat and F_hat as inputs",
                ));
            }
            self.parameters = parameters;
        }
        for (k, &vr) in value_references.iter().enumerate() {
            match (self.access[vr as usize].location, value_at(k)) {
                (Location::TorqueStart(i), Value::Real(x)) => self.v_start[i] = x,
                (Location::TorqueLimit(i), Value::Real(x)) => self.torque_limits[i] = x,
                (Location::Input(index), Value::Real(x)) => self.inputs[index] = x,
                _ => {}
            }
        }
        Ok(())
    }

    pub fn set_real(&mut self, value_references: &[u32], values: &[f64]) -> Result<(), FmiError> {
        // The per-step batch holds finite inputs only: check and store without the
        // general path; anything else (or any refusal) takes the general path.
        // Most masters pass the same run of consecutive input references every
        // step: that is one copy.
        if let Some(store) = self.consecutive_inputs(value_references) {
            if all_finite(values) {
                self.inputs[store].copy_from_slice(&values[..value_references.len()]);
                return Ok(());
            }
        }
        let input_index = &self.input_index;
        let plain_inputs = value_references
            .iter()
            .zip(values)
            .fold(true, |plain, (&vr, x)| {
                let is_input = input_index
                    .get(vr as usize)
                    .is_some_and(|&index| index != NOT_AN_INPUT);
                plain & is_input & x.is_finite()
            });
        if plain_inputs {
            for (&vr, &x) in value_references.iter().zip(values) {
                self.inputs[input_index[vr as usize] as usize] = x;
            }
            return Ok(());
        }
        self.set_values(
            value_references,
            |k| Value::Real(values[k]),
            ScalarType::Real,
        )
    }

    /// The input store range that `value_references` address, if they are
    /// consecutive input references.
    fn consecutive_inputs(&self, value_references: &[u32]) -> Option<std::ops::Range<usize>> {
        consecutive_run(
            value_references,
            self.first_input_reference?,
            self.inputs.len(),
        )
    }

    pub fn set_integer(
        &mut self,
        value_references: &[u32],
        values: &[i32],
    ) -> Result<(), FmiError> {
        self.set_values(
            value_references,
            |k| Value::Integer(values[k]),
            ScalarType::Integer,
        )
    }

    /// `fmi2SetRealInputDerivatives`: checked, then ignored, since the law holds
    /// its inputs over a step (canInterpolateInputs = false); says so with a warning.
    pub fn set_real_input_derivatives(
        &mut self,
        value_references: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<Status, FmiError> {
        for ((&vr, &order), &value) in value_references.iter().zip(orders).zip(values) {
            self.typed_access(vr, ScalarType::Real)?;
            let variable = &self.variables[vr as usize];
            if variable.causality != Causality::Input {
                return Err(FmiError::error(format!(
                    "{} is not an input",
                    variable.name
                )));
            }
            if order < 1 {
                return Err(FmiError::error(format!(
                    "order = {order} for {}: must be >= 1",
                    variable.name
                )));
            }
            if !value.is_finite() {
                return Err(FmiError::error(format!(
                    "derivative of {} = {value}: must be a finite number",
                    variable.name
                )));
            }
        }
        if !value_references.is_empty() {
            self.log(
                Status::Warning,
                Category::Warning,
                "fmi2SetRealInputDerivatives: ignored; inputs are held constant over a step (canInterpolateInputs = false)",
            );
            return Ok(Status::Warning);
        }
        Ok(Status::Ok)
    }

    /// `dv/dt` over the last step (0 before the first, and for a mean to
    /// hold): `v` is linear in each step. A master that reads it ramps the
    /// torque, which the law is told.
    pub fn get_real_output_derivatives(
        &mut self,
        value_references: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), FmiError> {
        for (&vr, &order) in value_references.iter().zip(orders) {
            self.typed_access(vr, ScalarType::Real)?;
            let variable = &self.variables[vr as usize];
            if !matches!(variable.location, Location::Output(OutputKind::Torque, _)) {
                return Err(FmiError::error(format!(
                    "{} has no output derivative; only v[i] has (maxOutputDerivativeOrder = 1)",
                    variable.name
                )));
            }
            if order != 1 {
                return Err(FmiError::error(format!(
                    "order = {order} for {}: only order 1 is provided (maxOutputDerivativeOrder = 1)",
                    variable.name
                )));
            }
        }
        for (&vr, value) in value_references.iter().zip(values.iter_mut()) {
            if let Location::Output(OutputKind::Torque, i) = self.access[vr as usize].location {
                *value = self.controller.as_ref().map_or(0.0, |c| c.torque_rate(i));
            }
        }
        self.torque_rate_read = true;
        Ok(())
    }
}
