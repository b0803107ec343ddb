//! One FMU instance: the FMI 2.0 co-simulation state machine, validation of
//! every value a master passes, the law's steps and the FMU state. Safe Rust;
//! the C ABI layer only converts pointers to slices and calls in here.

mod fmu_state;
mod lifecycle;
mod model;
mod nominal;
mod values;

pub use fmu_state::Snapshot;
pub(crate) use nominal::NominalModel;
pub use values::default_input;
use values::{consecutive_torques, contiguous_inputs, input_count, PackedVariable, NOT_AN_INPUT};

use super::parameters::Value;
use super::variables::{
    variables, Causality, InputKind, Location, OutputKind, ScalarType, Variable,
};
use ftc_fmi2_export::{Category, FmiError, MachineState, Session, Status};
use ftc_law::estimation::{AccelerationEstimator, Differentiator};
use ftc_law::DivergenceWatch;
use ftc_law::{
    all_finite, AccelerationSource, Controller, ControllerState, CouplingInForce, InertiaEstimate,
    Measurement, NominalSource, Parameters, Source, StepReport,
};
use serde::{Deserialize, Serialize};

pub struct Instance {
    n: usize,
    variables: Vec<Variable>,
    access: Vec<PackedVariable>,
    /// For each value reference, its index in the input store, or `NOT_AN_INPUT`.
    input_index: Vec<u32>,
    /// The value reference of input store entry 0 when the inputs' references
    /// are consecutive in store order (the variable table makes them so).
    first_input_reference: Option<u32>,
    /// The value reference of `v[1]` when the torques' references are
    /// consecutive (the variable table makes them so).
    first_torque_reference: Option<u32>,
    session: Session,
    time: f64,
    parameters: Parameters,
    v_start: Vec<f64>,
    torque_limits: Vec<f64>,
    inputs: Vec<f64>,
    controller: Option<Controller>,
    acceleration_estimator: Option<AccelerationEstimator>,
    reference_estimator: Option<Differentiator>,
    /// `q'', q_d', q_d'', q_d'''` the law used in the last step, and the next step's.
    used: Vec<f64>,
    used_candidate: Vec<f64>,
    watch: DivergenceWatch,
    /// How `q''` was taken as last logged, and when the coupling was first
    /// inferred.
    coupling_logged: Option<(CouplingInForce, f64)>,
    /// A change of the coupling not logged yet, and since when it has held.
    coupling_pending: Option<(CouplingInForce, f64)>,
    /// The nominal model packaged in the FMU, if it has one.
    nominal: Option<NominalModel>,
    /// The master has read the torque's rate: it ramps the torque over each
    /// step (first-order hold).
    torque_rate_read: bool,
    /// The standard's function names, as the messages cite them.
    calls: &'static CallNames,
}

/// The FMI functions an instance's messages refer the master to.
pub struct CallNames {
    pub exit_initialization: &'static str,
    pub do_step: &'static str,
    pub reset: &'static str,
}

pub const FMI2_CALLS: CallNames = CallNames {
    exit_initialization: "fmi2ExitInitializationMode",
    do_step: "fmi2DoStep",
    reset: "fmi2Reset",
};

impl Instance {
    /// A fresh instance for `n` joints (the FMU learns `n` from its package),
    /// with the nominal model packaged beside it.
    pub(crate) fn new(
        n: usize,
        nominal: Option<NominalModel>,
        session: Session,
        calls: &'static CallNames,
    ) -> Self {
        let variables = variables(n);
        let access = variables
            .iter()
            .map(|v| PackedVariable {
                scalar_type: v.scalar_type,
                causality: v.causality,
                location: v.location,
            })
            .collect();
        let input_index: Vec<u32> = variables
            .iter()
            .map(|v| match v.location {
                Location::Input(index) => index as u32,
                _ => NOT_AN_INPUT,
            })
            .collect();
        let first_input_reference = contiguous_inputs(&input_index);
        let first_torque_reference = consecutive_torques(&variables, n);
        let mut instance = Instance {
            n,
            variables,
            access,
            input_index,
            first_input_reference,
            first_torque_reference,
            session,
            time: 0.0,
            parameters: crate::parameters::start_parameters(false),
            v_start: Vec::new(),
            torque_limits: Vec::new(),
            inputs: Vec::new(),
            controller: None,
            acceleration_estimator: None,
            reference_estimator: None,
            used: Vec::new(),
            used_candidate: Vec::new(),
            watch: DivergenceWatch::new(0),
            coupling_logged: None,
            coupling_pending: None,
            nominal,
            torque_rate_read: false,
            calls,
        };
        instance.set_start_values();
        instance
    }

    fn set_start_values(&mut self) {
        let n = self.n;
        self.session.machine = MachineState::Instantiated;
        self.time = 0.0;
        self.parameters = crate::parameters::start_parameters(self.nominal.is_some());
        self.v_start = vec![0.0; n];
        self.torque_limits = vec![0.0; n];
        self.inputs = (0..input_count(n)).map(|i| default_input(n, i)).collect();
        self.controller = None;
        self.torque_rate_read = false;
        self.acceleration_estimator = None;
        self.reference_estimator = None;
        self.used = vec![0.0; 4 * n];
        self.used_candidate = vec![0.0; 4 * n];
        self.watch = DivergenceWatch::new(n);
        self.coupling_logged = None;
        self.coupling_pending = None;
    }

    pub fn log(&self, status: Status, category: Category, message: &str) {
        self.session.log(status, category, message)
    }

    pub(crate) fn session(&self) -> &Session {
        &self.session
    }

    pub(crate) fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    pub(crate) fn dof(&self) -> usize {
        self.n
    }

    pub(crate) fn has_nominal_model(&self) -> bool {
        self.nominal.is_some()
    }

    pub(crate) fn time(&self) -> f64 {
        self.time
    }

    pub(crate) fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    /// The same instance for `n` joints: the law's parameters kept, every
    /// per-joint value at its start value.
    pub(crate) fn resize(&mut self, n: usize) {
        let session = std::mem::replace(&mut self.session, Session::new(None, false));
        let parameters = self.parameters.clone();
        *self = Instance::new(n, self.nominal.take(), session, self.calls);
        self.parameters = parameters;
    }
}
