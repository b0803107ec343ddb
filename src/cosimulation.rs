//! A scenario as users couple it: the controller FMU and an arm FMU made from
//! the scenario's arm, stepped by the coupling master of `ftc-master`. The
//! reference (and, with a nominal model, `M_hat` and `F_hat` from the arm's
//! reported `q, q', q''`) is set on the controller before every step, as a
//! signal source would.
//!
//! The same scenario as a closed system of three FMUs (the trajectory FMU in
//! place of the signal source) is an SSP file: [`write_system`] writes it,
//! [`through_ssp`] runs one.

use crate::fmu_controller::{initialize, initialize3, joints, m_hat_names};
use crate::scenario::{QddotConnection, Scenario};
use ftc_arm_fmu::PlantPackage;
use ftc_dynamics::ChainDefinition;
use ftc_fmu::parameters::{self, Field, Value};
use ftc_fmu::variables::InputKind;
use ftc_law::{InertiaEstimate, NominalSource, Parameters};
use ftc_master::fmi3::{Elements, Fmu3};
use ftc_master::ssp::{
    identifier, ComponentSource, Parameter, ParameterValue, SspFile, SystemStructure,
};
use ftc_master::{Component, Connection, Coupling, Fmu, LogRecord, Member, Port, System};
use ftc_sim::reference::{Reference, ReferenceSample};
use ftc_sim::{Hold, Sample, StepSchedule, Trace};
use std::path::Path;

/// The names the components have in connections and SSP files.
pub const CONTROLLER: &str = "controller";
pub const ARM: &str = "arm";
pub const TRAJECTORY: &str = "trajectory";

/// The controller FMU of a run, in either version of the standard.
#[derive(Clone, Copy)]
pub enum ControllerFmu<'a> {
    Fmi2(&'a Fmu),
    /// Its `n` is set to the scenario's joints in Configuration Mode.
    Fmi3(&'a Fmu3),
}

impl<'a> From<&'a Fmu> for ControllerFmu<'a> {
    fn from(fmu: &'a Fmu) -> Self {
        ControllerFmu::Fmi2(fmu)
    }
}

impl<'a> From<&'a Fmu3> for ControllerFmu<'a> {
    fn from(fmu: &'a Fmu3) -> Self {
        ControllerFmu::Fmi3(fmu)
    }
}

impl<'a> ControllerFmu<'a> {
    /// An instance with `parameters` and `v_start`, initialized at `t = 0`,
    /// as a system's component.
    pub fn initialized(
        self,
        parameters: &Parameters,
        v_start: &[f64],
    ) -> Result<Member<'a>, String> {
        let text = |e: ftc_master::CallError| e.to_string();
        match self {
            ControllerFmu::Fmi2(fmu) => {
                let slave = fmu.instantiate(CONTROLLER, false).map_err(text)?;
                initialize(fmu, &slave, parameters, v_start)?;
                Ok(slave.into())
            }
            ControllerFmu::Fmi3(fmu) => {
                let slave = fmu.instantiate(CONTROLLER, false).map_err(text)?;
                initialize3(fmu, &slave, parameters, v_start)?;
                Ok(Elements::new(slave).map_err(text)?.into())
            }
        }
    }
}

/// The arm FMU's package for a scenario: its arm, initial state and sub-steps.
pub fn plant_package(scenario: &Scenario) -> PlantPackage {
    PlantPackage {
        arm: scenario.arm_definition.clone(),
        q_start: scenario.config.q0.clone(),
        qdot_start: scenario.config.qdot0.clone(),
        substeps: scenario.config.substeps,
    }
}

fn port(component: &str, base: &str, i: usize) -> Port {
    Port {
        component: component.into(),
        variable: format!("{base}[{i}]"),
    }
}

/// The pair's connections for `n` joints: the arm's `q, qdot` and (where
/// `qddot` says so) `qddot` into the controller, the controller's `v` into
/// the arm.
pub fn pair_connections(n: usize, qddot: QddotConnection) -> Vec<Connection> {
    let signals: &[&str] = match qddot {
        QddotConnection::Connected => &["q", "qdot", "qddot"],
        QddotConnection::NotConnected => &["q", "qdot"],
    };
    let mut connections = Vec::with_capacity(4 * n);
    for i in 1..=n {
        for &signal in signals {
            connections.push(Connection {
                from: port(ARM, signal, i),
                to: port(CONTROLLER, signal, i),
            });
        }
        connections.push(Connection {
            from: port(CONTROLLER, "v", i),
            to: port(ARM, "v", i),
        });
    }
    connections
}

/// The connections of the closed system: the pair's, and the trajectory's
/// `q_d, q_d_dot, q_d_ddot, q_d_dddot` into the controller's inputs of the
/// same names.
pub fn system_connections(n: usize, qddot: QddotConnection) -> Vec<Connection> {
    let mut connections = pair_connections(n, qddot);
    for kind in REFERENCE_INPUTS {
        for i in 1..=n {
            connections.push(Connection {
                from: port(TRAJECTORY, kind.name(), i),
                to: port(CONTROLLER, kind.name(), i),
            });
        }
    }
    connections
}

const REFERENCE_INPUTS: [InputKind; 4] = [
    InputKind::DesiredPosition,
    InputKind::DesiredVelocity,
    InputKind::DesiredAcceleration,
    InputKind::DesiredJerk,
];

/// The system structure of `scenario`, named `name` (an identifier), with
/// the controller's `parameters` (every one, and `v_start`), its FMUs under
/// `resources/`.
pub fn system_structure(
    scenario: &Scenario,
    name: &str,
    parameters: &Parameters,
) -> SystemStructure {
    let n = scenario.dof();
    let source = |name: &str, model: &str| ComponentSource {
        name: name.into(),
        source: format!("resources/{model}.fmu"),
    };
    let at = |variable: String| Port {
        component: CONTROLLER.into(),
        variable,
    };
    let mut values: Vec<Parameter> = Field::all()
        .map(|field| Parameter {
            at: at(field.name().into()),
            value: match parameters::get(parameters, field) {
                Value::Real(x) => ParameterValue::Real(x),
                Value::Integer(i) => ParameterValue::Integer(i),
            },
        })
        .collect();
    values.extend(
        scenario
            .config
            .v0
            .iter()
            .enumerate()
            .map(|(i, &v)| Parameter {
                at: at(format!("v_start[{}]", i + 1)),
                value: ParameterValue::Real(v),
            }),
    );
    SystemStructure {
        name: name.into(),
        description: scenario.name.clone(),
        components: vec![
            source(CONTROLLER, ftc_fmu::description::MODEL_NAME),
            source(ARM, ftc_arm_fmu::variables::MODEL_NAME),
            source(TRAJECTORY, ftc_trajectory_fmu::MODEL_NAME),
        ],
        connections: system_connections(n, scenario.qddot),
        parameters: values,
        start_time: 0.0,
        stop_time: scenario.config.duration,
        step_size: match scenario.config.steps {
            StepSchedule::Fixed(h) => Some(h),
            StepSchedule::Variable { .. } => None,
        },
    }
}

/// The version of the FMI standard a controller FMU is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FmiVersion {
    #[value(name = "2")]
    Two,
    #[value(name = "3")]
    Three,
}

/// The controller FMU `scenario`'s runs use, in `version` of the standard,
/// as the bytes of its archive: for its joints, with its nominal model
/// packaged when it says `inertia_estimate = "packaged"`.
pub fn controller_fmu_for(scenario: &Scenario, version: FmiVersion) -> Result<Vec<u8>, String> {
    match (version, packaged_chain(scenario)) {
        (FmiVersion::Two, Some(chain)) => {
            ftc_packaging::controller_fmu_with_model(chain, Path::new(""), &[])
        }
        (FmiVersion::Two, None) => ftc_packaging::controller_fmu(scenario.dof(), &[]),
        (FmiVersion::Three, Some(chain)) => {
            ftc_packaging::controller_fmu3_with_model(chain, Path::new(""))
        }
        (FmiVersion::Three, None) => ftc_packaging::controller_fmu3(),
    }
}

/// The nominal model the controller FMU of `scenario` carries, if it says
/// `inertia_estimate = "packaged"`.
pub fn packaged_chain(scenario: &Scenario) -> Option<&ChainDefinition> {
    scenario
        .nominal_chain
        .as_ref()
        .filter(|_| scenario.parameters.estimation.nominal == NominalSource::Packaged)
}

/// Writes `scenario` as an SSP file whose system is named after the file's
/// stem: the controller, arm and trajectory FMUs, their connections, and the
/// controller's parameters. A URDF arm's file is read relative to
/// `urdf_folder`.
pub fn write_system(scenario: &Scenario, urdf_folder: &Path, out: &Path) -> Result<(), String> {
    let packaged = scenario.parameters.estimation.nominal == NominalSource::Packaged;
    if scenario.parameters.inertia_estimate == InertiaEstimate::Model && !packaged {
        return Err(
            "controller.inertia_estimate = \"model\" takes M_hat and F_hat from a signal source, \
             which an SSP file does not have; set inertia_estimate = \"packaged\" (a URDF arm) \
             or \"scalar\" to write one"
                .into(),
        );
    }
    if let StepSchedule::Variable { .. } = scenario.config.steps {
        return Err(
            "variable_step: a system file runs on one fixed communication step; give step = a number of seconds instead to write one"
                .into(),
        );
    }
    let stem = out.file_stem().unwrap_or_default().to_string_lossy();
    let structure = system_structure(scenario, &identifier(&stem), &scenario.parameters);
    let fmus = vec![
        controller_fmu_for(scenario, FmiVersion::Two)?,
        ftc_packaging::plant_fmu(&plant_package(scenario), urdf_folder)?,
        ftc_packaging::trajectory_fmu(&scenario.trajectory)?,
    ];
    let files: Vec<(String, Vec<u8>)> = structure
        .components
        .iter()
        .map(|c| c.source.clone())
        .zip(fmus)
        .collect();
    ftc_packaging::ssp::write_ssp(&structure.to_ssd(), &files, out)
}

/// Runs an SSP file written by [`write_system`] with the Rust master, in
/// `coupling` order at the step `h` from its start to its stop time, and
/// records the arm's `q, q'`, the trajectory's `q_d` and the controller's
/// `v, s, kappa`.
pub fn through_ssp(path: &Path, coupling: Coupling, h: f64) -> Result<Trace, String> {
    through_ssp_from(path, coupling, h, Start::Exchanged)
}

/// What the inputs hold at the first step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// Every input from its producer's output at the start time: the arm's
    /// first acceleration is under the controller's starting torque.
    Exchanged,
    /// No exchange before the first step: the first step's exchange reads
    /// the arm's acceleration as its initialization left it, under its own
    /// start torque, as a loop does that reads every output before it sets
    /// any input.
    AsInitialized,
}

/// [`through_ssp`], the inputs at the first step as `start` says.
pub fn through_ssp_from(
    path: &Path,
    coupling: Coupling,
    h: f64,
    start: Start,
) -> Result<Trace, String> {
    let ssp = SspFile::open(path)?;
    let fmus = ssp.load_fmus()?;
    let mut system = ssp.system(&fmus, coupling)?;
    let structure = &ssp.structure;
    let fmu_of = |name: &str| {
        structure
            .components
            .iter()
            .position(|c| c.name == name)
            .map(|i| &fmus[i])
            .ok_or_else(|| format!("{}: no component named {name}", path.display()))
    };
    let (controller_fmu, arm_fmu, trajectory_fmu) =
        (fmu_of(CONTROLLER)?, fmu_of(ARM)?, fmu_of(TRAJECTORY)?);
    let n = joints(controller_fmu);
    let controller = system
        .component(CONTROLLER)
        .ok_or_else(|| format!("{}: no component named {CONTROLLER}", path.display()))?;
    let mut record = ControllerRecord::new(controller, n)?;
    let arm_state: Vec<u32> = ["q", "qdot"]
        .iter()
        .map(|base| arm_fmu.element_references(base, n))
        .collect::<Result<Vec<_>, _>>()?
        .concat();
    let desired = trajectory_fmu.element_references(InputKind::DesiredPosition.name(), n)?;
    let steps = ((structure.stop_time - structure.start_time) / h).round() as usize;
    let mut samples = Vec::with_capacity(steps + 1);
    let (mut state, mut q_d) = (vec![0.0; 2 * n], vec![0.0; n]);
    if start == Start::Exchanged {
        start_exchange(&mut system)?;
    }
    for k in 0..=steps {
        let t = structure.start_time + k as f64 * h;
        let component = |name| system.component(name).expect("checked above");
        read(component(ARM), ARM, t, &arm_state, &mut state)?;
        read(component(TRAJECTORY), TRAJECTORY, t, &desired, &mut q_d)?;
        let (q, qdot) = state.split_at(n);
        samples.push(record.sample(component(CONTROLLER), t, q, qdot, &q_d)?);
        if k == steps {
            break;
        }
        system.step(t, h).map_err(|e| format!("at t = {t}: {e}"))?;
    }
    let log = members_log(&system, &[CONTROLLER, ARM, TRAJECTORY]);
    Ok(Trace { samples, log })
}

/// What a run records of the controller after each step: `v`, `s` and `kappa`.
struct ControllerRecord {
    references: Vec<u32>,
    values: Vec<f64>,
}

impl ControllerRecord {
    fn new(controller: &Member, n: usize) -> Result<Self, String> {
        let references: Vec<u32> = [
            controller.element_references("v", n)?,
            controller.element_references("s", n)?,
            vec![controller.value_reference("kappa")?],
        ]
        .concat();
        let values = vec![0.0; references.len()];
        Ok(ControllerRecord { references, values })
    }

    /// Reads the controller's outputs now and returns the sample at `t`
    /// with the arm's `q, q'` and the reference's `q_d`.
    fn sample(
        &mut self,
        controller: &Member,
        t: f64,
        q: &[f64],
        qdot: &[f64],
        q_d: &[f64],
    ) -> Result<Sample, String> {
        read(
            controller,
            CONTROLLER,
            t,
            &self.references,
            &mut self.values,
        )?;
        let n = q.len();
        let (v, rest) = self.values.split_at(n);
        Ok(Sample::new(
            t,
            q,
            qdot,
            q_d,
            v,
            Some(&rest[..n]),
            Some(rest[n]),
        ))
    }
}

/// Reads `references` of `slave` into `values`.
/// Reads `references` of the component `name` at `t`; a refusal says when
/// and which component.
fn read(
    slave: &Member,
    name: &str,
    t: f64,
    references: &[u32],
    values: &mut [f64],
) -> Result<(), String> {
    slave
        .get_real(references, values)
        .map(|_| ())
        .map_err(|e| format!("at t = {t}: {name}: {e}"))
}

/// The scenario run as the pair of FMUs under `coupling`, with the law's
/// `parameters` as given (`acceleration_timing` included). The arm holds each
/// torque over the step, or under first-order hold ramps it with the
/// derivative the controller FMU gives (`fmi2GetRealOutputDerivatives`, set
/// on the arm by `fmi2SetRealInputDerivatives`).
pub fn through_pair<'a>(
    controller_fmu: impl Into<ControllerFmu<'a>>,
    arm_fmu: &Fmu,
    scenario: &Scenario,
    parameters: &Parameters,
    coupling: Coupling,
    progress: &mut dyn FnMut(f64),
) -> Result<Trace, String> {
    let controller_fmu = controller_fmu.into();
    let n = scenario.dof();
    let h = match scenario.config.steps {
        StepSchedule::Fixed(h) => h,
        StepSchedule::Variable { .. } => {
            return Err(
                "a pair of FMUs runs on a fixed communication step; use master = \"in-process\" for a variable one"
                    .into(),
            )
        }
    };
    if scenario.config.noise.position > 0.0 || scenario.config.noise.velocity > 0.0 {
        return Err(
            "measurement noise is added by the in-process loop only; use master = \"in-process\""
                .into(),
        );
    }
    let controller_joints = match controller_fmu {
        ControllerFmu::Fmi2(fmu) => joints(fmu),
        ControllerFmu::Fmi3(_) => n,
    };
    if controller_joints != n || arm_fmu.input_len("v") != n {
        return Err(format!(
            "the scenario's arm has {n} joints; the controller FMU has {controller_joints}, the arm FMU {}",
            arm_fmu.input_len("v")
        ));
    }
    let text = |e: ftc_master::CallError| e.to_string();
    let controller = controller_fmu.initialized(parameters, &scenario.config.v0)?;
    let arm = arm_fmu.instantiate(ARM, false).map_err(text)?;
    arm.setup_experiment(0.0, None).map_err(text)?;
    arm.enter_initialization_mode().map_err(text)?;
    arm.exit_initialization_mode().map_err(text)?;

    let reference_inputs: Vec<u32> = REFERENCE_INPUTS
        .iter()
        .map(|kind| controller.element_references(kind.name(), n))
        .collect::<Result<Vec<_>, _>>()?
        .concat();
    let model_inputs: Vec<u32> = controller
        .element_references(InputKind::FHat.name(), n)?
        .into_iter()
        .map(Ok)
        .chain(m_hat_names(n).map(|name| controller.value_reference(&name)))
        .collect::<Result<_, String>>()?;
    let arm_state: Vec<u32> = ["q", "qdot", "qddot"]
        .iter()
        .map(|base| arm_fmu.element_references(base, n))
        .collect::<Result<Vec<_>, _>>()?
        .concat();
    let mut record = ControllerRecord::new(&controller, n)?;

    let mut system = System::new(
        vec![
            Component {
                name: CONTROLLER.into(),
                slave: controller,
            },
            Component {
                name: ARM.into(),
                slave: arm.into(),
            },
        ],
        &pair_connections(n, scenario.qddot),
        coupling,
    )
    .map_err(|e| e.to_string())?;
    if scenario.pair_hold == Hold::FirstOrder && system.hold_first_order() == 0 {
        return Err(
            "hold = \"first-order\": the pair's torque cannot ramp, since this master passes \
             output derivatives between FMI 2.0 FMUs only; use hold = \"zero-order\", or \
             master = \"in-process\""
                .into(),
        );
    }
    let nominal = scenario
        .nominal
        .as_ref()
        .filter(|_| {
            parameters.inertia_estimate == InertiaEstimate::Model
                && parameters.estimation.nominal == NominalSource::Inputs
        })
        .map(|model| model.plant());

    let steps = (scenario.config.duration / h).round() as usize;
    let mut samples = Vec::with_capacity(steps + 1);
    let mut r = ReferenceSample::zeros(n);
    let mut state = vec![0.0; 3 * n];
    let mut reference_values = vec![0.0; 4 * n];
    let mut model_values = vec![0.0; n + n * n];
    start_exchange(&mut system)?;
    for k in 0..=steps {
        let t = k as f64 * h;
        let controller = system
            .component(CONTROLLER)
            .expect("the pair has a controller");
        let arm = system.component(ARM).expect("the pair has an arm");
        read(arm, ARM, t, &arm_state, &mut state)?;
        scenario.trajectory.sample_into(t, &mut r);
        let (q, rest) = state.split_at(n);
        let (qdot, qddot) = rest.split_at(n);
        samples.push(record.sample(controller, t, q, qdot, &r.q)?);
        if k == steps {
            break;
        }
        for (block, values) in reference_values
            .chunks_exact_mut(n)
            .zip([&r.q, &r.qdot, &r.qddot, &r.qdddot])
        {
            block.copy_from_slice(values);
        }
        controller
            .set_real(&reference_inputs, &reference_values)
            .map_err(text)?;
        if let Some(model) = nominal {
            let (f_hat, m_hat) = model_values.split_at_mut(n);
            f_hat.copy_from_slice(model.bias_rate(q, qdot, qddot).total().as_slice());
            m_hat.copy_from_slice(model.inertia(q).transpose().as_slice());
            controller
                .set_real(&model_inputs, &model_values)
                .map_err(text)?;
        }
        system.step(t, h).map_err(|e| format!("at t = {t}: {e}"))?;
        progress(t + h);
    }
    let log = members_log(&system, &[CONTROLLER, ARM]);
    Ok(Trace { samples, log })
}

/// What the members `names` of `system` logged, as lines of a trace's log,
/// member after member.
fn members_log(system: &System, names: &[&str]) -> Vec<String> {
    names
        .iter()
        .flat_map(|&name| {
            let member = system.component(name).expect("the system has its members");
            logged(name, member.log())
        })
        .collect()
}

/// `records` as lines of a trace's log, each naming `component`.
pub fn logged(component: &str, records: Vec<LogRecord>) -> impl Iterator<Item = String> + '_ {
    records
        .into_iter()
        .map(move |record| format!("{component}: {record}"))
}

/// Every connected input from its producer's output at the start time,
/// before the first step: the arm then reports its first acceleration under
/// the controller's starting torque, not under its own start value.
fn start_exchange(system: &mut System) -> Result<(), String> {
    system
        .exchange()
        .map_err(|e| format!("at the start time: {e}"))
}
