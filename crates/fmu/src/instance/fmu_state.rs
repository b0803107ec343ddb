//! The FMU state: the snapshot of everything a rollback restores.

use super::*;

/// Everything a rollback restores: the FMU state of `fmi2GetFMUstate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub dof: usize,
    pub machine: MachineState,
    pub time: f64,
    pub parameters: Parameters,
    pub v_start: Vec<f64>,
    pub torque_limits: Vec<f64>,
    pub inputs: Vec<f64>,
    pub law: Option<(ControllerState, StepReport)>,
    pub acceleration_estimator: Option<AccelerationEstimator>,
    pub reference_estimator: Option<Differentiator>,
    pub used: Vec<f64>,
    pub watch: DivergenceWatch,
}

impl Instance {
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            dof: self.n,
            machine: self.session.machine,
            time: self.time,
            parameters: self.parameters.clone(),
            v_start: self.v_start.clone(),
            torque_limits: self.torque_limits.clone(),
            inputs: self.inputs.clone(),
            law: self
                .controller
                .as_ref()
                .map(|c| (c.state().clone(), c.report().clone())),
            acceleration_estimator: self.acceleration_estimator.clone(),
            reference_estimator: self.reference_estimator.clone(),
            used: self.used.clone(),
            watch: self.watch.clone(),
        }
    }

    /// Checks a snapshot against this instance before anything is changed.
    pub fn validate(&self, snapshot: &Snapshot) -> Result<(), FmiError> {
        let n = self.n;
        let refuse = |what: String| Err(FmiError::error(format!("FMU state refused: {what}")));
        if snapshot.dof != n {
            return refuse(format!(
                "it is for {} joints, this instance has {n}",
                snapshot.dof
            ));
        }
        if snapshot.parameters.estimation.nominal == NominalSource::Packaged
            && self.nominal.is_none()
        {
            return refuse(
                "its inertia_estimate = 2 needs a nominal model packaged in the FMU, which this one does not have"
                    .into(),
            );
        }
        if snapshot.v_start.len() != n
            || snapshot.torque_limits.len() != n
            || snapshot.used.len() != 4 * n
            || snapshot.inputs.len() != input_count(n)
            || snapshot.watch.dof() != n
        {
            return refuse("its vectors have the wrong lengths".into());
        }
        let stepping = matches!(
            snapshot.machine,
            MachineState::StepComplete
                | MachineState::StepFailed
                | MachineState::StepCanceled
                | MachineState::Terminated
        );
        let before_initialization = matches!(
            snapshot.machine,
            MachineState::Instantiated | MachineState::InitializationMode
        );
        if (stepping && snapshot.law.is_none()) || (before_initialization && snapshot.law.is_some())
        {
            return refuse(format!(
                "state {:?} does not fit its law state",
                snapshot.machine
            ));
        }
        if let Some((state, report)) = &snapshot.law {
            let lengths_ok = [
                &state.z,
                &state.e_ddot_0,
                &state.fade,
                &state.v,
                &state.output,
                &report.qddot,
                &report.qddot_jump,
                &report.jump_miss,
                &report.e,
                &report.s,
                &report.u0,
                &report.u,
                &report.vdot,
                &report.disturbance,
                &report.v_start,
                &report.output_start,
                &report.rate_start,
            ]
            .iter()
            .all(|v| v.len() == n)
                && state.response.fits(n)
                && state.coupling.fits(n);
            if !lengths_ok {
                return refuse("its law state has the wrong lengths".into());
            }
            if let Err(e) = snapshot.parameters.check() {
                return refuse(format!("its parameters break a rule: {e}"));
            }
            let e = &snapshot.parameters.estimation;
            let acceleration = &snapshot.acceleration_estimator;
            let reference = &snapshot.reference_estimator;
            if acceleration.as_ref().map(AccelerationEstimator::source)
                != e.acceleration.estimator()
                || acceleration.as_ref().is_some_and(|a| a.channels() != n)
                || reference.is_some() != (e.reference == Source::Estimated)
                || reference.as_ref().is_some_and(|d| d.channels() != n)
            {
                return refuse("its estimators do not fit its parameters".into());
            }
        }
        Ok(())
    }

    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<(), FmiError> {
        self.validate(snapshot)?;
        let controller = match &snapshot.law {
            None => None,
            Some((state, report)) => {
                let refuse =
                    |e: ftc_law::ParameterError| FmiError::error(format!("FMU state refused: {e}"));
                let mut controller =
                    Controller::new(&snapshot.parameters, &snapshot.v_start).map_err(refuse)?;
                controller.restore(state.clone(), report.clone());
                controller
                    .set_torque_limits(&snapshot.torque_limits)
                    .map_err(refuse)?;
                Some(controller)
            }
        };
        self.session.machine = snapshot.machine;
        self.time = snapshot.time;
        self.parameters = snapshot.parameters.clone();
        self.v_start.clone_from(&snapshot.v_start);
        self.torque_limits.clone_from(&snapshot.torque_limits);
        self.inputs.clone_from(&snapshot.inputs);
        self.controller = controller;
        self.acceleration_estimator
            .clone_from(&snapshot.acceleration_estimator);
        self.reference_estimator
            .clone_from(&snapshot.reference_estimator);
        self.used.clone_from(&snapshot.used);
        self.watch.clone_from(&snapshot.watch);
        self.coupling_logged = self
            .controller
            .as_ref()
            .filter(|c| c.coupling_inferred())
            .map(|c| (c.coupling_in_force(), f64::NEG_INFINITY));
        self.coupling_pending = None;
        Ok(())
    }
}
