//! The instance's life: experiment setup, initialization, the law's steps,
//! and reset.

use super::*;

/// s after the first verdict on the coupling during which a change is the
/// inference settling, not the master changing.
const SETTLING: f64 = 0.01;

/// s a changed coupling stays in force after settling before it is logged
/// (with the time it changed): the inference revises a verdict for a step or
/// three now and then and goes back, which is no change to report.
const CONFIRMING: f64 = 0.005;

impl Instance {
    /// Checks the parameters as a whole and starts the law at `v = v_start`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        let exit = self.calls.exit_initialization;
        let again = |e: ftc_law::ParameterError| {
            FmiError::error(format!("{e}; correct it and call {exit} again"))
        };
        let mut controller = Controller::new(&self.parameters, &self.v_start).map_err(again)?;
        controller
            .set_torque_limits(&self.torque_limits)
            .map_err(again)?;
        let (acceleration_estimator, reference_estimator) = self.estimators()?;
        self.acceleration_estimator = acceleration_estimator;
        self.reference_estimator = reference_estimator;
        self.controller = Some(controller);
        self.watch = DivergenceWatch::new(self.n);
        self.coupling_logged = None;
        self.coupling_pending = None;
        Ok(())
    }

    /// The estimators the parameters ask for: of `q''` from `q'`, and an
    /// order-4 differentiator of `q_d` (its derivatives 1 to 3).
    fn estimators(
        &self,
    ) -> Result<(Option<AccelerationEstimator>, Option<Differentiator>), FmiError> {
        let e = &self.parameters.estimation;
        let acceleration =
            AccelerationEstimator::new(e.acceleration, e.lipschitz_acceleration, self.n)
                .map_err(FmiError::error)?;
        let reference = match e.reference {
            Source::Input => None,
            Source::Estimated => Some(
                Differentiator::new(4, e.lipschitz_reference, self.n).map_err(FmiError::error)?,
            ),
        };
        Ok((acceleration, reference))
    }

    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
    ) -> Result<(), FmiError> {
        let (t, h) = (current_communication_point, communication_step_size);
        let n = self.n;
        let inputs = &self.inputs;
        let input = |kind: InputKind| &inputs[kind.offset(n)..kind.offset(n) + kind.len(n)];
        // What the law uses: the inputs, or the differentiators' estimates at t.
        let controller = self
            .controller
            .as_mut()
            .expect("stepping is reached only by exiting initialization, which builds the law");
        let used = &mut self.used_candidate;
        let (used_acceleration, used_reference) = used.split_at_mut(n);
        // With the source inferred, the law takes the input or the estimate.
        let inferred = self.parameters.estimation.acceleration == AccelerationSource::Inferred;
        match &self.acceleration_estimator {
            Some(estimator) => estimator.estimate_into(
                input(InputKind::Velocity),
                &controller.report().qddot_jump,
                used_acceleration,
            ),
            None => used_acceleration.copy_from_slice(input(InputKind::Acceleration)),
        }
        match &self.reference_estimator {
            Some(estimator) => {
                for (derivative, block) in (1..=3).zip(used_reference.chunks_exact_mut(n)) {
                    estimator.estimates_into(derivative, block);
                }
            }
            // q_d', q_d'', q_d''' follow each other in the input store: one copy.
            None => {
                let start = InputKind::DesiredVelocity.offset(n);
                used_reference.copy_from_slice(&inputs[start..start + 3 * n]);
            }
        }
        let (q, qdot) = (input(InputKind::Position), input(InputKind::Velocity));
        // The acceleration the law takes, as its last inference says.
        let taken = match controller.acceleration_in_force().0 {
            AccelerationSource::Input if inferred => input(InputKind::Acceleration),
            _ => &used[..n],
        };
        let packaged = match &mut self.nominal {
            Some(model) if self.parameters.estimation.nominal == NominalSource::Packaged => {
                model.evaluate(q, qdot, taken);
                Some(&*model)
            }
            _ => None,
        };
        let (f_hat, m_hat) = match packaged {
            Some(model) => (model.f_hat(), Some(model.m_hat())),
            None => (
                input(InputKind::FHat),
                (self.parameters.inertia_estimate == InertiaEstimate::Model)
                    .then(|| input(InputKind::MHat)),
            ),
        };
        let measurement = Measurement {
            t,
            q,
            qdot,
            qddot: if inferred {
                input(InputKind::Acceleration)
            } else {
                &used[..n]
            },
            qddot_estimate: inferred.then(|| &used[..n]),
            q_d: input(InputKind::DesiredPosition),
            q_d_dot: &used[n..2 * n],
            q_d_ddot: &used[2 * n..3 * n],
            q_d_dddot: &used[3 * n..],
            f_hat,
            m_hat,
            torque_ramped: self.torque_rate_read,
        };
        controller
            .step(&measurement, h)
            .map_err(|e| FmiError::error(format!("at t = {t}: {e}")))?;
        if let Some(estimator) = &mut self.acceleration_estimator {
            estimator.advance(input(InputKind::Velocity), h);
        }
        if let Some(estimator) = &mut self.reference_estimator {
            estimator.advance(input(InputKind::DesiredPosition), h);
        }
        // The acceleration the law used, corrected for the torque's timing.
        self.used_candidate[..n].copy_from_slice(&controller.report().qddot);
        let inferred_coupling = controller
            .coupling_inferred()
            .then(|| controller.coupling_in_force());
        if let Some(symptom) = self.watch.observe(controller.report()) {
            self.log(
                Status::Warning,
                Category::Warning,
                &format!("{}: at t = {t}: {symptom}", self.calls.do_step),
            );
        }
        if let Some(taken) = inferred_coupling {
            self.log_coupling(taken, t);
        }
        std::mem::swap(&mut self.used, &mut self.used_candidate);
        self.time = t + h;
        Ok(())
    }

    /// Logs how `q''` is taken and which torque is handed out once they are
    /// first inferred, and again when they change: as an event while the
    /// inference settles (the first [`SETTLING`] s after its first verdict),
    /// as a warning after that, once the change has held for [`CONFIRMING`]
    /// s. Formatted only for a logger that takes it: the steps of a master
    /// without one allocate nothing.
    fn log_coupling(&mut self, taken: CouplingInForce, t: f64) {
        let call = self.calls.do_step;
        let (status, category, message, since) = match self.coupling_logged {
            None => (Status::Ok, Category::Events, "", t),
            Some((logged, _)) if logged == taken => {
                self.coupling_pending = None;
                return;
            }
            Some((_, first)) if t < first + SETTLING => {
                (Status::Ok, Category::Events, "revised while settling: ", t)
            }
            Some(_) => match self.coupling_pending {
                Some((pending, since)) if pending == taken => {
                    if t < since + CONFIRMING {
                        return;
                    }
                    (
                        Status::Warning,
                        Category::Warning,
                        "the coupling in force changed: ",
                        since,
                    )
                }
                _ => {
                    self.coupling_pending = Some((taken, t));
                    return;
                }
            },
        };
        self.coupling_pending = None;
        if self.session.logs(category) {
            self.log(
                status,
                category,
                &format!(
                    "{call}: at t = {since}: {message}{}; {}",
                    taken.acceleration.describe(),
                    taken.torque_output.describe()
                ),
            );
        }
        let first = self.coupling_logged.map_or(t, |(_, first)| first);
        self.coupling_logged = Some((taken, first));
    }
}
