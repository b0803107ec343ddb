//! One arm FMU instance: the arm's state, its values, its steps and its FMU state.

use crate::description::model_description;
use crate::variables::{Block, PlantPackage, Variable, MAX_SUBSTEPS, PACKAGE_FILE};
use ftc_fmi2_export::description::path_from_file_uri;
use ftc_fmi2_export::{FmiError, MachineState, Model, Session, Snapshots, StateFormat, Status};
use ftc_sim::integrate;
use ftc_sim::plant::Plant;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

const FORMAT: StateFormat = StateFormat {
    tag: *b"FTCA",
    version: 2,
};

pub struct ArmInstance {
    session: Session,
    n: usize,
    package: PlantPackage,
    resources: PathBuf,
    plant: Box<dyn Plant>,
    /// The disturbance gain `plant` was built with.
    plant_gain: f64,
    values: Values,
    /// `v + tau_ext`, and its rate over a step (0 unless the master sets
    /// the inputs' derivatives).
    torque: Vec<f64>,
    torque_rate: Vec<f64>,
    /// `q''` at the current state under the current torques, filled by the
    /// reads that ask for it.
    qddot: Vec<f64>,
    /// Whether `qddot` is that of the current values: masters read outputs
    /// one at a time, and each read of an acceleration would otherwise
    /// evaluate the dynamics again. Every call that changes a value clears it.
    qddot_current: bool,
    /// The state a step computes, kept only if it is finite.
    q_next: Vec<f64>,
    qdot_next: Vec<f64>,
}

/// What a rollback restores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    machine: MachineState,
    values: Values,
}

/// Everything that changes but the state-machine state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Values {
    time: f64,
    q: Vec<f64>,
    qdot: Vec<f64>,
    /// `v[1..n]` then `tau_ext[1..n]`, and their first derivatives as the
    /// master set them (`fmi2SetRealInputDerivatives`): over a step the
    /// inputs follow `inputs + (t - t_k) rates`.
    inputs: Vec<f64>,
    input_rates: Vec<f64>,
    q_start: Vec<f64>,
    qdot_start: Vec<f64>,
    substeps: usize,
    disturbance_gain: f64,
}

impl ArmInstance {
    fn start_values(package: &PlantPackage) -> Values {
        let n = package.q_start.len();
        Values {
            time: 0.0,
            q: package.q_start.clone(),
            qdot: package.qdot_start.clone(),
            inputs: vec![0.0; 2 * n],
            input_rates: vec![0.0; 2 * n],
            q_start: package.q_start.clone(),
            qdot_start: package.qdot_start.clone(),
            substeps: package.substeps,
            disturbance_gain: 1.0,
        }
    }

    fn variable(&self, value_reference: u32) -> Result<Variable, FmiError> {
        Variable::of_reference(self.n, value_reference).ok_or_else(|| {
            let count = Variable::DisturbanceGain.reference(self.n) as usize + 1;
            FmiError::unknown_reference(value_reference, count)
        })
    }

    fn before_initialization_ends(&self) -> bool {
        matches!(
            self.session.machine,
            MachineState::Instantiated | MachineState::InitializationMode
        )
    }

    /// Where an input's value (and its rate) is kept: `v[i]`, then `tau_ext[i]`.
    fn input_index(&self, variable: Variable) -> Option<usize> {
        match variable {
            Variable::Element(Block::Torque, i) => Some(i),
            Variable::Element(Block::ExternalTorque, i) => Some(self.n + i),
            _ => None,
        }
    }

    fn torque_into(&mut self) {
        let n = self.n;
        let (v, external) = self.values.inputs.split_at(n);
        for ((t, v), e) in self.torque.iter_mut().zip(v).zip(external) {
            *t = v + e;
        }
        let (v, external) = self.values.input_rates.split_at(n);
        for ((t, v), e) in self.torque_rate.iter_mut().zip(v).zip(external) {
            *t = v + e;
        }
    }

    fn rebuild_plant(&mut self, gain: f64) -> Result<(), FmiError> {
        if gain != self.plant_gain {
            self.plant = self
                .package
                .arm
                .with_disturbance_gain(gain)
                .build(&self.resources)
                .map_err(FmiError::error)?;
            self.plant_gain = gain;
        }
        Ok(())
    }

    fn real_value(&self, variable: Variable) -> Result<f64, FmiError> {
        let starting = self.before_initialization_ends();
        let values = &self.values;
        Ok(match variable {
            Variable::Element(Block::Torque, i) => values.inputs[i],
            Variable::Element(Block::ExternalTorque, i) => values.inputs[self.n + i],
            Variable::Element(Block::Position, i) if starting => values.q_start[i],
            Variable::Element(Block::Velocity, i) if starting => values.qdot_start[i],
            Variable::Element(Block::Position, i) => values.q[i],
            Variable::Element(Block::Velocity, i) => values.qdot[i],
            Variable::Element(Block::PositionStart, i) => values.q_start[i],
            Variable::Element(Block::VelocityStart, i) => values.qdot_start[i],
            Variable::DisturbanceGain => values.disturbance_gain,
            Variable::Element(Block::Acceleration, i) => self.qddot[i],
            Variable::Substeps => {
                return Err(FmiError::error(
                    "substeps is Integer: read it with fmi2GetInteger",
                ))
            }
        })
    }

    /// `q''` at the current state under the torques set now, into `qddot`.
    fn update_accelerations(&mut self) -> Result<(), FmiError> {
        if self.qddot_current {
            return Ok(());
        }
        self.torque_into();
        let (q, qdot) = if self.before_initialization_ends() {
            (&self.values.q_start, &self.values.qdot_start)
        } else {
            (&self.values.q, &self.values.qdot)
        };
        self.plant
            .acceleration_into(self.values.time, q, qdot, &self.torque, &mut self.qddot);
        if self.qddot.iter().all(|x| x.is_finite()) {
            self.qddot_current = true;
            Ok(())
        } else {
            Err(FmiError::error(format!(
                "the arm's acceleration is not finite at t = {} under the torque {:?} N m",
                self.values.time, self.torque
            )))
        }
    }

    fn check_real(&self, variable: Variable, value: f64) -> Result<(), FmiError> {
        let parameter = match variable {
            Variable::Element(block, _) if block.is_output() => {
                return Err(FmiError::error(format!(
                    "{} is an output: it cannot be set",
                    variable.name()
                )))
            }
            Variable::Substeps => {
                return Err(FmiError::error(format!(
                    "{} is Integer: set it with fmi2SetInteger",
                    variable.name()
                )))
            }
            Variable::Element(block, _) => !block.is_input(),
            Variable::DisturbanceGain => true,
        };
        if parameter && !self.before_initialization_ends() {
            return Err(FmiError::error(format!(
                "{} is a fixed parameter: it can be set only before fmi2ExitInitializationMode",
                variable.name()
            )));
        }
        if !value.is_finite() {
            return Err(FmiError::error(format!(
                "{} = {value}: expected a finite number",
                variable.name()
            )));
        }
        Ok(())
    }
}

impl Model for ArmInstance {
    fn instantiate(guid: &str, resource_location: &str, session: Session) -> Result<Self, String> {
        let resources = path_from_file_uri(resource_location)?;
        let path = resources.join(PACKAGE_FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let package: PlantPackage =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let plant = package
            .arm
            .build(&resources)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let n = plant.dof();
        if package.q_start.len() != n || package.qdot_start.len() != n {
            return Err(format!(
                "{}: q_start and qdot_start need {n} values each, one per joint",
                path.display()
            ));
        }
        if package.substeps == 0 || package.substeps > MAX_SUBSTEPS as usize {
            return Err(format!(
                "{}: substeps = {}; expected 1 to {MAX_SUBSTEPS}",
                path.display(),
                package.substeps
            ));
        }
        let (_, expected) = model_description(&package);
        if guid != expected {
            return Err(format!(
                "fmuGUID = {guid} does not match the packaged arm's {expected}; repackage the FMU"
            ));
        }
        Ok(ArmInstance {
            session,
            n,
            values: Self::start_values(&package),
            package,
            resources,
            plant,
            plant_gain: 1.0,
            torque: vec![0.0; n],
            torque_rate: vec![0.0; n],
            qddot: vec![0.0; n],
            qddot_current: false,
            q_next: vec![0.0; n],
            qdot_next: vec![0.0; n],
        })
    }

    fn session(&self) -> &Session {
        &self.session
    }

    fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    fn time(&self) -> f64 {
        self.values.time
    }

    fn setup_experiment(&mut self, start_time: f64) -> Result<(), FmiError> {
        self.qddot_current = false;
        self.values.time = start_time;
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.qddot_current = false;
        self.rebuild_plant(self.values.disturbance_gain)?;
        self.values.q.clone_from(&self.values.q_start);
        self.values.qdot.clone_from(&self.values.qdot_start);
        Ok(())
    }

    fn reset(&mut self) -> Result<(), FmiError> {
        self.qddot_current = false;
        self.values = Self::start_values(&self.package);
        self.rebuild_plant(1.0)
    }

    fn do_step(&mut self, point: f64, step: f64) -> Result<(), FmiError> {
        let (t, h) = (point, step);
        self.torque_into();
        self.q_next.copy_from_slice(&self.values.q);
        self.qdot_next.copy_from_slice(&self.values.qdot);
        // A master that read q'' after setting the torques (Gauss-Seidel,
        // dependency order) has had the first stage's slope computed already.
        let known = (self.qddot_current && t == self.values.time).then_some(self.qddot.as_slice());
        integrate(
            self.plant.as_ref(),
            t,
            h,
            self.values.substeps,
            &mut self.q_next,
            &mut self.qdot_next,
            &self.torque,
            &self.torque_rate,
            known,
        );
        self.qddot_current = false;
        if !self
            .q_next
            .iter()
            .chain(&self.qdot_next)
            .all(|x| x.is_finite())
        {
            return Err(FmiError::error(format!(
                "the arm's state is not finite after the step from t = {t} under the torque {:?} N m; the state at t is kept",
                self.torque
            )));
        }
        std::mem::swap(&mut self.values.q, &mut self.q_next);
        std::mem::swap(&mut self.values.qdot, &mut self.qdot_next);
        // A ramped input goes on along its ramp: q'' read now is under the
        // torque the ramp has reached.
        for (input, rate) in self.values.inputs.iter_mut().zip(&self.values.input_rates) {
            *input += h * rate;
        }
        self.values.time = t + h;
        Ok(())
    }

    fn get_real(&mut self, value_references: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        let n = self.n;
        let reads_acceleration = value_references.iter().any(|&vr| {
            matches!(
                Variable::of_reference(n, vr),
                Some(Variable::Element(Block::Acceleration, _))
            )
        });
        if reads_acceleration {
            self.update_accelerations()?;
        }
        for (&vr, value) in value_references.iter().zip(values.iter_mut()) {
            let variable = self.variable(vr)?;
            *value = self.real_value(variable)?;
        }
        Ok(())
    }

    fn get_integer(
        &mut self,
        value_references: &[u32],
        values: &mut [i32],
    ) -> Result<(), FmiError> {
        for (&vr, value) in value_references.iter().zip(values.iter_mut()) {
            match self.variable(vr)? {
                Variable::Substeps => *value = self.values.substeps as i32,
                other => {
                    return Err(FmiError::error(format!(
                        "{} (value reference {vr}) is Real: read it with fmi2GetReal",
                        other.name()
                    )))
                }
            }
        }
        Ok(())
    }

    fn set_real(&mut self, value_references: &[u32], values: &[f64]) -> Result<(), FmiError> {
        self.qddot_current = false;
        for (&vr, &value) in value_references.iter().zip(values) {
            self.check_real(self.variable(vr)?, value)?;
        }
        let n = self.n;
        for (&vr, &value) in value_references.iter().zip(values) {
            let target = match self.variable(vr)? {
                Variable::Element(Block::Torque, i) => &mut self.values.inputs[i],
                Variable::Element(Block::ExternalTorque, i) => &mut self.values.inputs[n + i],
                Variable::Element(Block::PositionStart, i) => &mut self.values.q_start[i],
                Variable::Element(Block::VelocityStart, i) => &mut self.values.qdot_start[i],
                Variable::DisturbanceGain => &mut self.values.disturbance_gain,
                other => unreachable!("{other:?} was refused by check_real"),
            };
            *target = value;
        }
        Ok(())
    }

    fn set_integer(&mut self, value_references: &[u32], values: &[i32]) -> Result<(), FmiError> {
        self.qddot_current = false;
        for (&vr, &value) in value_references.iter().zip(values) {
            match self.variable(vr)? {
                Variable::Substeps if !self.before_initialization_ends() => {
                    return Err(FmiError::error(
                        "substeps is a fixed parameter: it can be set only before fmi2ExitInitializationMode",
                    ))
                }
                Variable::Substeps if !(1..=MAX_SUBSTEPS).contains(&value) => {
                    return Err(FmiError::error(format!(
                        "substeps = {value}: expected 1 to {MAX_SUBSTEPS}"
                    )))
                }
                Variable::Substeps => {}
                other => {
                    return Err(FmiError::error(format!(
                        "{} (value reference {vr}) is Real: set it with fmi2SetReal",
                        other.name()
                    )))
                }
            }
        }
        if let Some(&value) = values.last() {
            self.values.substeps = value as usize;
        }
        Ok(())
    }

    fn set_real_input_derivatives(
        &mut self,
        value_references: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<Status, FmiError> {
        for ((&vr, &order), &value) in value_references.iter().zip(orders).zip(values) {
            let variable = self.variable(vr)?;
            if self.input_index(variable).is_none() {
                return Err(FmiError::error(format!(
                    "{} is not an input: only v[i] and tau_ext[i] take derivatives",
                    variable.name()
                )));
            }
            if order != 1 {
                return Err(FmiError::error(format!(
                    "order = {order} for {}: only the first derivative is used (the torque is linear over a step)",
                    variable.name()
                )));
            }
            if !value.is_finite() {
                return Err(FmiError::error(format!(
                    "derivative of {} = {value}: expected a finite number",
                    variable.name()
                )));
            }
        }
        for (&vr, &value) in value_references.iter().zip(values) {
            if let Some(index) = self.variable(vr).ok().and_then(|v| self.input_index(v)) {
                self.values.input_rates[index] = value;
            }
        }
        Ok(Status::Ok)
    }

    fn name_and_type(&self, value_reference: u32) -> Result<(String, &'static str), FmiError> {
        let variable = self.variable(value_reference)?;
        let type_name = if variable == Variable::Substeps {
            "Integer"
        } else {
            "Real"
        };
        Ok((variable.name(), type_name))
    }
}

impl Snapshots for ArmInstance {
    type Snapshot = Snapshot;

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            machine: self.session.machine,
            values: self.values.clone(),
        }
    }

    fn validate(&self, snapshot: &Snapshot) -> Result<(), FmiError> {
        let n = self.n;
        let values = &snapshot.values;
        let lengths = [
            values.q.len(),
            values.qdot.len(),
            values.q_start.len(),
            values.qdot_start.len(),
        ];
        if lengths.iter().any(|&l| l != n)
            || values.inputs.len() != 2 * n
            || values.input_rates.len() != 2 * n
        {
            return Err(FmiError::error(format!(
                "FMU state refused: it is not for this {n}-joint arm"
            )));
        }
        if values.substeps == 0 || values.substeps > MAX_SUBSTEPS as usize {
            return Err(FmiError::error(format!(
                "FMU state refused: substeps = {}",
                values.substeps
            )));
        }
        Ok(())
    }

    fn restore(&mut self, snapshot: &Snapshot) -> Result<(), FmiError> {
        self.qddot_current = false;
        self.validate(snapshot)?;
        self.rebuild_plant(snapshot.values.disturbance_gain)?;
        self.values.clone_from(&snapshot.values);
        self.session.machine = snapshot.machine;
        Ok(())
    }

    fn serialize(snapshot: &Snapshot) -> Vec<u8> {
        FORMAT.serialize(snapshot.values.q.len(), snapshot)
    }

    fn deserialize(bytes: &[u8]) -> Result<Snapshot, FmiError> {
        let (n, snapshot): (usize, Snapshot) = FORMAT.deserialize(bytes)?;
        if snapshot.values.q.len() != n {
            return Err(FmiError::error(
                "serialized FMU state refused: header and payload disagree on the number of joints",
            ));
        }
        Ok(snapshot)
    }
}
