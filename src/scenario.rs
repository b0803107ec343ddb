//! Scenario files: an arm, a trajectory, a disturbance, an initial state, the
//! controller's parameters, the steps and the duration, in TOML or JSON.
//! Every refusal names the file, the key and the reason.

use ftc_dynamics::{ChainDefinition, Model, Payload};
use ftc_fmu::parameters::{self, Field, Value};
use ftc_law::{NominalSource, Parameters, TorqueOutput};
use ftc_master::Coupling;
use ftc_sim::arm::ArmDefinition;
use ftc_sim::bounds;
use ftc_sim::bounds::random_scales;
use ftc_sim::plant::{Disturbance, Link, PlanarArm, Plant};
use ftc_sim::reference::{PointToPoint, Profile, Reference, Sampled, Sinusoids, Trajectory};
use ftc_sim::urdf::UrdfArm;
use ftc_sim::{Hold, MeasurementNoise, SimConfig, StepSchedule};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// A refused scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    pub file: PathBuf,
    /// Line and column, for a syntax or type error the parser located.
    pub position: Option<(usize, usize)>,
    /// The key, as a path (`arm.links[1].mass`); empty for the whole file.
    pub key: String,
    pub reason: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.position {
            write!(f, ":{line}:{column}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": {}", self.key)?;
        }
        write!(f, ": {}", self.reason)
    }
}

impl std::error::Error for ScenarioError {}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum ArmKind {
    /// The 2-DOF vertical arm of docs/law.md section 7, with its disturbance.
    TwoLink,
    /// Links given one by one.
    Planar,
    /// Links shrinking geometrically from the base ([`PlanarArm::tapered`]).
    Tapered,
    /// A serial arm read from its URDF file.
    Urdf,
}

/// `arm.joints`: a count for the tapered arm, the controlled joints' names for
/// a URDF arm.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum JointsSpec {
    Count(usize),
    Names(Vec<String>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkSpec {
    mass: f64,
    length: f64,
    center_of_mass: Option<f64>,
    inertia: Option<f64>,
    #[serde(default)]
    rotor_inertia: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmSpec {
    kind: ArmKind,
    gravity: Option<f64>,
    links: Option<Vec<LinkSpec>>,
    joints: Option<JointsSpec>,
    /// URDF: the file, relative to the scenario's folder.
    file: Option<PathBuf>,
    /// URDF: the joints that are not controlled, held at these values (0 for
    /// any not named).
    locked: Option<BTreeMap<String, f64>>,
    base_mass: Option<f64>,
    mass_ratio: Option<f64>,
    base_length: Option<f64>,
    length_ratio: Option<f64>,
    rotor_inertia: Option<f64>,
    /// Every body's mass and inertias times these factors, one per body:
    /// the true arm off what the rest of the section gives (a `[model]`
    /// stays relative to the latter).
    mass_scales: Option<Vec<f64>>,
    /// kg, a point mass the true arm carries (a `[model]` does not know
    /// it): at the tip of a planar arm's last link, or for a URDF arm at
    /// `payload_at` (m, in the last controlled joint's frame; default its
    /// origin).
    payload: Option<f64>,
    payload_at: Option<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DisturbanceSpec {
    amplitudes: Vec<f64>,
    #[serde(default)]
    growth_rate: f64,
    #[serde(default = "one")]
    growth_power: f64,
    frequencies: Option<Vec<f64>>,
    phases: Option<Vec<f64>>,
    #[serde(default)]
    position_coupling: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum TrajectoryKind {
    Sines,
    PointToPoint,
    Csv,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrajectorySpec {
    kind: TrajectoryKind,
    offsets: Option<Vec<f64>>,
    amplitudes: Option<Vec<f64>>,
    frequencies: Option<Vec<f64>>,
    phases: Option<Vec<f64>>,
    start: Option<Vec<f64>>,
    goal: Option<Vec<f64>>,
    t_start: Option<f64>,
    duration: Option<f64>,
    profile: Option<Profile>,
    file: Option<PathBuf>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialSpec {
    q: Option<Vec<f64>>,
    /// Added to `q` (or to the trajectory's start): an initial tracking error.
    error: Option<Vec<f64>>,
    qdot: Option<Vec<f64>>,
    v: Option<InitialTorque>,
}

/// The torque at the start: given joint by joint, or `"gravity"`, the
/// gravity torque at the initial posture of the nominal model (of the arm
/// where there is none), as a robot's own controller holds it before the run.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum InitialTorque {
    Values(Vec<f64>),
    Named(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VariableStep {
    min: f64,
    max: f64,
    #[serde(default)]
    seed: u64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelSpec {
    /// Masses and inertias of the nominal model relative to the arm's: one
    /// factor for every body, or one per body.
    mass_scale: Option<ScaleSpec>,
    /// Or each body's factor drawn uniformly from `[low, high]`, from `seed`.
    mass_band: Option<[f64; 2]>,
    #[serde(default)]
    seed: u64,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum ScaleSpec {
    Uniform(f64),
    PerBody(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsSpec {
    #[serde(default = "default_bound_samples")]
    samples: usize,
    #[serde(default = "default_margin")]
    margin: f64,
}

/// Settings of the controllers `compare` runs beside the law.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineSettings {
    /// PD computed torque: critically damped at this bandwidth, 1/s.
    #[serde(default = "default_pd_bandwidth")]
    pub pd_bandwidth: f64,
    /// Boundary-layer sliding mode: `sigma = e' + lambda e`, 1/s.
    #[serde(default = "default_pd_bandwidth")]
    pub smc_lambda: f64,
    /// Boundary-layer width of the sliding mode, rad/s.
    #[serde(default = "default_boundary_layer")]
    pub smc_boundary_layer: f64,
}

impl Default for BaselineSettings {
    fn default() -> Self {
        BaselineSettings {
            pd_bandwidth: default_pd_bandwidth(),
            smc_lambda: default_pd_bandwidth(),
            smc_boundary_layer: default_boundary_layer(),
        }
    }
}

/// A parameter as written in the file: a number, or the name of a choice.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum ParameterText {
    Integer(i64),
    Real(f64),
    Name(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    duration: f64,
    #[serde(default = "default_step")]
    step: f64,
    variable_step: Option<VariableStep>,
    /// First-order in the tool's loop where the file gives none; a pair's
    /// master then holds the torque.
    hold: Option<Hold>,
    #[serde(default = "default_substeps")]
    substeps: usize,
    arm: ArmSpec,
    disturbance: Option<DisturbanceSpec>,
    trajectory: TrajectorySpec,
    #[serde(default)]
    initial: InitialSpec,
    noise: Option<MeasurementNoise>,
    model: Option<ModelSpec>,
    bounds: Option<BoundsSpec>,
    #[serde(default)]
    controller: BTreeMap<String, ParameterText>,
    #[serde(default)]
    baselines: BaselineSettings,
    #[serde(default)]
    cosimulation: CosimulationSpec,
}

/// How `simulate` and `compare` run the controller and the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Master {
    /// The pair of FMUs, stepped in Jacobi order: the arm's `qddot` is the one
    /// of the step just ended. Under first-order hold the arm continues the
    /// torque handed out at the point at the rate of the step before.
    #[default]
    Jacobi,
    /// The pair of FMUs in Gauss-Seidel order, the controller first: its
    /// `qddot` is read after the arm got the current torque. Under
    /// first-order hold the arm ramps from the torque at the step's start at
    /// the rate the controller's step gives.
    GaussSeidel,
    /// The pair of FMUs stepped side by side, each point's inputs set in
    /// dependency order (OMSimulator's master): the arm's `qddot` is read
    /// after it got the new torque.
    DependencyOrder,
    /// The controller FMU in the tool's own loop, the arm in-process: noise
    /// and variable steps are available only here.
    InProcess,
}

impl Master {
    /// The coupling order of a pair of FMUs; `None` for the in-process loop.
    pub fn coupling(self) -> Option<Coupling> {
        match self {
            Master::Jacobi => Some(Coupling::Jacobi),
            Master::GaussSeidel => Some(Coupling::GaussSeidel),
            Master::DependencyOrder => Some(Coupling::DependencyOrder),
            Master::InProcess => None,
        }
    }
}

#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CosimulationSpec {
    #[serde(default)]
    master: Master,
    #[serde(default)]
    qddot: QddotConnection,
}

/// Whether a pair's arm FMU `qddot` is connected to the controller's
/// (an arm that reports no acceleration leaves it at its start value).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QddotConnection {
    #[default]
    Connected,
    NotConnected,
}

fn one() -> f64 {
    1.0
}
fn default_step() -> f64 {
    1e-3
}
fn default_substeps() -> usize {
    4
}
fn default_bound_samples() -> usize {
    2000
}
fn default_margin() -> f64 {
    1.2
}
fn default_pd_bandwidth() -> f64 {
    10.0
}
fn default_boundary_layer() -> f64 {
    0.05
}

/// The arm of a scenario.
#[derive(Debug, Clone)]
pub enum Arm {
    Planar(PlanarArm),
    Urdf(Box<UrdfArm>),
}

impl Arm {
    pub fn plant(&self) -> &dyn Plant {
        match self {
            Arm::Planar(arm) => arm,
            Arm::Urdf(arm) => arm.as_ref(),
        }
    }

    fn set_disturbance(&mut self, disturbance: Disturbance) {
        match self {
            Arm::Planar(arm) => arm.disturbance = disturbance,
            Arm::Urdf(arm) => arm.disturbance = disturbance,
        }
    }

    /// This arm carrying `payload`: at a planar arm's tip, or where it says
    /// on a URDF arm's last body.
    fn with_payload(&self, payload: Payload) -> Result<Arm, String> {
        Ok(match self {
            Arm::Planar(arm) => Arm::Planar(arm.with_tip_payload(payload.mass)),
            Arm::Urdf(arm) => {
                let model = arm.model.with_payload(payload).map_err(|e| e.to_string())?;
                Arm::Urdf(Box::new(UrdfArm::new(model, arm.disturbance.clone())))
            }
        })
    }

    /// A nominal model of this arm: body `i`'s mass and inertias multiplied by
    /// `scales[i]`.
    pub fn with_mass_scales(&self, scales: &[f64]) -> Arm {
        match self {
            Arm::Planar(arm) => Arm::Planar(arm.with_mass_scales(scales)),
            Arm::Urdf(arm) => Arm::Urdf(Box::new(arm.with_mass_scales(scales))),
        }
    }
}

/// A checked scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub arm: Arm,
    /// The arm as data, for the arm FMU.
    pub arm_definition: ArmDefinition,
    pub master: Master,
    /// Whether the pair's master connects the arm's `qddot`.
    pub qddot: QddotConnection,
    /// How a pair's arm FMU sees the torque inside a step: the file's hold,
    /// or zero-order where it gives none (`config.hold`, the tool's loop's,
    /// is then first-order).
    pub pair_hold: Hold,
    /// The model that supplies `M_hat` and `F_hat`, if the file gives one.
    pub nominal: Option<Arm>,
    /// For a URDF arm, that model as a chain the controller FMU can carry
    /// (`inertia_estimate = "packaged"`).
    pub nominal_chain: Option<ChainDefinition>,
    pub trajectory: Trajectory,
    pub config: SimConfig,
    pub parameters: Parameters,
    pub baselines: BaselineSettings,
}

impl Scenario {
    pub fn dof(&self) -> usize {
        self.arm.plant().dof()
    }

    /// Reads a `.toml` or `.json` file; a CSV trajectory is read relative to it.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.to_path_buf(),
            position: None,
            key: String::new(),
            reason: format!("cannot read: {e}"),
        })?;
        let format = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        Scenario::parse(&text, format, path)
    }

    /// Parses `text` as `format` ("toml" or "json"); `path` names it in errors
    /// and anchors a relative CSV path.
    pub fn parse(text: &str, format: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let file = parse_file(text, format, path)?;
        let context = Context { path };
        context.resolve(file)
    }
}

fn parse_file(text: &str, format: &str, path: &Path) -> Result<ScenarioFile, ScenarioError> {
    let error = |position, key: String, reason: String| ScenarioError {
        file: path.to_path_buf(),
        position,
        key,
        reason,
    };
    let key_of = |path: &serde_path_to_error::Path| {
        let key = path.to_string();
        if key == "." {
            String::new()
        } else {
            key
        }
    };
    match format {
        "toml" => {
            let deserializer = toml::Deserializer::parse(text).map_err(|e| {
                error(
                    line_and_column(text, e.span()),
                    String::new(),
                    e.message().to_string(),
                )
            })?;
            serde_path_to_error::deserialize(deserializer).map_err(|e| {
                let key = key_of(e.path());
                let inner = e.into_inner();
                error(
                    line_and_column(text, inner.span()),
                    key,
                    inner.message().to_string(),
                )
            })
        }
        "json" => {
            let mut deserializer = serde_json::Deserializer::from_str(text);
            serde_path_to_error::deserialize(&mut deserializer).map_err(|e| {
                let key = key_of(e.path());
                let inner = e.into_inner();
                let reason = inner.to_string();
                // serde_json appends " at line L column C"; the position is reported apart.
                let reason = reason
                    .rsplit_once(" at line ")
                    .map_or(reason.clone(), |(message, _)| message.to_string());
                error(Some((inner.line(), inner.column())), key, reason)
            })
        }
        other => Err(error(
            None,
            String::new(),
            format!("unknown format {other:?}: expected a .toml or .json file"),
        )),
    }
}

fn line_and_column(text: &str, span: Option<std::ops::Range<usize>>) -> Option<(usize, usize)> {
    let offset = span?.start.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    Some((line, column))
}

struct Context<'a> {
    path: &'a Path,
}

type Checked<T> = Result<T, ScenarioError>;

impl Context<'_> {
    fn fail<T>(&self, key: &str, reason: impl Into<String>) -> Checked<T> {
        Err(ScenarioError {
            file: self.path.to_path_buf(),
            position: None,
            key: key.to_string(),
            reason: reason.into(),
        })
    }

    fn required<T>(&self, value: Option<T>, key: &str, kind: &str) -> Checked<T> {
        match value {
            Some(v) => Ok(v),
            None => self.fail(key, format!("is required for kind = \"{kind}\"")),
        }
    }

    fn refuse_present<T>(&self, value: &Option<T>, key: &str, kind: &str) -> Checked<()> {
        match value {
            Some(_) => self.fail(key, format!("does not apply to kind = \"{kind}\"")),
            None => Ok(()),
        }
    }

    fn positive(&self, x: f64, key: &str) -> Checked<f64> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            self.fail(key, format!("is {x}; expected a finite number > 0"))
        }
    }

    fn finite(&self, x: f64, key: &str) -> Checked<f64> {
        if x.is_finite() {
            Ok(x)
        } else {
            self.fail(key, format!("is {x}; expected a finite number"))
        }
    }

    /// The nominal model's factor for each of the `n` bodies.
    fn mass_scales(&self, model: ModelSpec, n: usize) -> Checked<Vec<f64>> {
        let scales = match (model.mass_scale, model.mass_band) {
            (Some(_), Some(_)) => {
                return self.fail("model", "gives both mass_scale and mass_band; expected one")
            }
            (None, None) => return self.fail("model", "expected mass_scale or mass_band"),
            (Some(ScaleSpec::Uniform(scale)), None) => {
                vec![self.positive(scale, "model.mass_scale")?; n]
            }
            (Some(ScaleSpec::PerBody(scales)), None) => {
                let scales = self.vector(scales, n, "model.mass_scale")?;
                for (i, &scale) in scales.iter().enumerate() {
                    self.positive(scale, &format!("model.mass_scale[{i}]"))?;
                }
                scales
            }
            (None, Some([low, high])) => {
                if !(low.is_finite() && high.is_finite() && 0.0 < low && low <= high) {
                    return self.fail(
                        "model.mass_band",
                        format!("is [{low}, {high}]; expected 0 < low <= high"),
                    );
                }
                random_scales(n, low, high, model.seed)
            }
        };
        Ok(scales)
    }

    fn vector(&self, values: Vec<f64>, n: usize, key: &str) -> Checked<Vec<f64>> {
        if values.len() != n {
            return self.fail(
                key,
                format!("has {} entries; the arm has {n} joints", values.len()),
            );
        }
        for (i, x) in values.iter().enumerate() {
            self.finite(*x, &format!("{key}[{i}]"))?;
        }
        Ok(values)
    }

    fn resolve(&self, file: ScenarioFile) -> Checked<Scenario> {
        let duration = self.positive(file.duration, "duration")?;
        let steps = match &file.variable_step {
            None => {
                let h = self.positive(file.step, "step")?;
                if h > duration {
                    return self.fail(
                        "step",
                        format!("is {h} s, longer than duration = {duration} s"),
                    );
                }
                StepSchedule::Fixed(h)
            }
            Some(variable) => {
                let min = self.positive(variable.min, "variable_step.min")?;
                let max = self.positive(variable.max, "variable_step.max")?;
                if max < min {
                    return self.fail("variable_step.max", format!("is {max}, below min = {min}"));
                }
                StepSchedule::Variable {
                    min,
                    max,
                    seed: variable.seed,
                }
            }
        };
        if file.substeps == 0 {
            return self.fail(
                "substeps",
                "is 0; expected at least 1 RK4 step per communication step",
            );
        }
        let described = self.arm(&file.arm)?;
        let n = described.plant().dof();
        let true_scales = match file.arm.mass_scales.clone() {
            Some(scales) => {
                let scales = self.vector(scales, n, "arm.mass_scales")?;
                for (i, &scale) in scales.iter().enumerate() {
                    self.positive(scale, &format!("arm.mass_scales[{i}]"))?;
                }
                scales
            }
            None => Vec::new(),
        };
        let mut arm = if true_scales.is_empty() {
            described.clone()
        } else {
            described.with_mass_scales(&true_scales)
        };
        let payload = match (file.arm.payload, file.arm.payload_at, &arm) {
            (None, Some(_), _) => {
                return self.fail("arm.payload_at", "is given without arm.payload")
            }
            (Some(_), Some(_), Arm::Planar(_)) => {
                return self.fail(
                    "arm.payload_at",
                    "is for URDF arms; a planar arm carries its payload at its tip",
                )
            }
            (Some(mass), at, _) => {
                if !(mass.is_finite() && mass >= 0.0) {
                    return self.fail(
                        "arm.payload",
                        format!("is {mass}; expected a finite mass >= 0 (kg)"),
                    );
                }
                Some(Payload {
                    mass,
                    at: at.unwrap_or([0.0; 3]),
                })
            }
            (None, None, _) => None,
        };
        if let Some(payload) = payload {
            arm = arm
                .with_payload(payload)
                .or_else(|e| self.fail("arm.payload_at", e))?;
        }
        if let Some(spec) = file.disturbance {
            arm.set_disturbance(self.disturbance(spec, n)?);
        }
        let arm_definition = self.arm_definition(&file.arm, &arm, &true_scales, payload);
        let trajectory = self.trajectory(file.trajectory, n, duration)?;
        let start = trajectory.sample(0.0);
        let mut q0 = match file.initial.q {
            Some(q) => self.vector(q, n, "initial.q")?,
            None => start.q,
        };
        if let Some(error) = file.initial.error {
            for (q, e) in q0.iter_mut().zip(self.vector(error, n, "initial.error")?) {
                *q += e;
            }
        }
        let qdot0 = match file.initial.qdot {
            Some(qdot) => self.vector(qdot, n, "initial.qdot")?,
            None => start.qdot,
        };
        let noise = file.noise.unwrap_or_default();
        for (value, key) in [
            (noise.position, "noise.position"),
            (noise.velocity, "noise.velocity"),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return self.fail(key, format!("is {value}; expected a finite number >= 0"));
            }
        }
        let nominal_scales = match file.model {
            Some(model) => Some(self.mass_scales(model, n)?),
            None => None,
        };
        let nominal = nominal_scales
            .as_ref()
            .map(|scales| described.with_mass_scales(scales));
        let nominal_chain = match (&arm_definition, nominal_scales) {
            (ArmDefinition::Urdf { chain, .. }, Some(scales)) => Some(ChainDefinition {
                mass_scales: scales,
                payload: None,
                ..chain.clone()
            }),
            _ => None,
        };
        let v0 = match file.initial.v {
            Some(InitialTorque::Values(v)) => self.vector(v, n, "initial.v")?,
            Some(InitialTorque::Named(word)) if word == "gravity" => {
                let model = nominal.as_ref().unwrap_or(&arm);
                model.plant().gravity(&q0).as_slice().to_vec()
            }
            Some(InitialTorque::Named(word)) => {
                return self.fail(
                    "initial.v",
                    format!("is {word:?}; expected {n} torques or \"gravity\""),
                )
            }
            None => vec![0.0; n],
        };
        let mut parameters = ftc_fmu::parameters::start_parameters(false);
        if let Some(spec) = file.bounds {
            if spec.samples == 0 {
                return self.fail("bounds.samples", "is 0; expected at least 1");
            }
            if !(spec.margin.is_finite() && spec.margin >= 1.0) {
                return self.fail(
                    "bounds.margin",
                    format!("is {}; expected a number >= 1", spec.margin),
                );
            }
            parameters = bounds::parameters_for(
                arm.plant(),
                duration,
                spec.samples,
                spec.margin,
                &parameters,
            )
            .0;
        }
        for (name, text) in &file.controller {
            self.set_parameter(&mut parameters, name, text)?;
        }
        if let Err(error) = parameters.check() {
            let keys: Vec<String> = error
                .names()
                .map(|name| format!("controller.{name}"))
                .collect();
            return self.fail(&keys.join(", "), error.to_string());
        }
        if parameters.estimation.nominal == NominalSource::Packaged && nominal_chain.is_none() {
            return self.fail(
                "controller.inertia_estimate",
                "is \"packaged\", the nominal model packaged in the FMU, which needs a URDF arm \
                 ([arm] kind = \"urdf\") and a nominal model ([model])",
            );
        }
        let hold = file.hold.unwrap_or(Hold::FirstOrder);
        let pair_hold = file.hold.unwrap_or(Hold::ZeroOrder);
        let gauss_seidel = file.cosimulation.master == Master::GaussSeidel;
        if parameters.torque_output == TorqueOutput::HeldMean && gauss_seidel {
            return self.fail(
                "controller.torque_output",
                "is \"held-mean\", the torque to hold over the step from the instant it is handed out, \
                 but a Gauss-Seidel master hands the arm the output of the step being taken: \
                 set torque_output = \"step-mean\" or \"inferred\"",
            );
        }
        if parameters.torque_output == TorqueOutput::StepMean && !gauss_seidel {
            return self.fail(
                "controller.torque_output",
                "is \"step-mean\", the torque for a master that has the arm hold the output of the step \
                 being taken (master = \"gauss-seidel\"), but this master holds each output over the \
                 step from the instant it is handed out: set torque_output = \"held-mean\" or \"inferred\"",
            );
        }
        let baselines = file.baselines;
        self.positive(baselines.pd_bandwidth, "baselines.pd_bandwidth")?;
        self.positive(baselines.smc_lambda, "baselines.smc_lambda")?;
        self.positive(baselines.smc_boundary_layer, "baselines.smc_boundary_layer")?;
        let name = file.name.unwrap_or_else(|| {
            self.path
                .file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Scenario {
            name,
            arm,
            arm_definition,
            master: file.cosimulation.master,
            qddot: file.cosimulation.qddot,
            pair_hold,
            nominal,
            nominal_chain,
            trajectory,
            config: SimConfig {
                steps,
                duration,
                substeps: file.substeps,
                hold,
                q0,
                qdot0,
                v0,
                noise,
                // The loop hands the law the acceleration its parameter says it reads.
                acceleration_timing: parameters.acceleration_timing,
            },
            parameters,
            baselines,
        })
    }

    fn arm(&self, spec: &ArmSpec) -> Checked<Arm> {
        let arm = match spec.kind {
            ArmKind::Urdf => Arm::Urdf(Box::new(self.urdf_arm(spec)?)),
            _ => Arm::Planar(self.planar_arm(spec)?),
        };
        let (n, max) = (arm.plant().dof(), ftc_fmu::variables::MAX_DOF);
        if n > max {
            return self.fail("arm", format!("has {n} joints; the FMU takes 1 to {max}"));
        }
        Ok(arm)
    }

    fn arm_definition(
        &self,
        spec: &ArmSpec,
        arm: &Arm,
        mass_scales: &[f64],
        payload: Option<Payload>,
    ) -> ArmDefinition {
        match arm {
            Arm::Planar(arm) => ArmDefinition::Planar(arm.clone()),
            Arm::Urdf(urdf) => ArmDefinition::Urdf {
                chain: ChainDefinition {
                    file: self
                        .path
                        .parent()
                        .unwrap_or(Path::new("."))
                        .join(spec.file.as_deref().unwrap_or(Path::new("")))
                        .to_string_lossy()
                        .into_owned(),
                    joints: urdf.model.joints.iter().map(|j| j.name.clone()).collect(),
                    locked: spec.locked.clone().unwrap_or_default(),
                    gravity: -urdf.model.gravity[2],
                    mass_scales: mass_scales.to_vec(),
                    payload,
                },
                disturbance: urdf.disturbance.clone(),
            },
        }
    }

    fn urdf_arm(&self, spec: &ArmSpec) -> Checked<UrdfArm> {
        let kind_name = "urdf";
        self.refuse_present(&spec.links, "arm.links", kind_name)?;
        for (value, key) in [
            (spec.base_mass, "arm.base_mass"),
            (spec.mass_ratio, "arm.mass_ratio"),
            (spec.base_length, "arm.base_length"),
            (spec.length_ratio, "arm.length_ratio"),
            (spec.rotor_inertia, "arm.rotor_inertia"),
        ] {
            self.refuse_present(&value, key, kind_name)?;
        }
        let file = self.required(spec.file.as_ref(), "arm.file", kind_name)?;
        let path = self.path.parent().unwrap_or(Path::new(".")).join(file);
        let controlled = match self.required(spec.joints.as_ref(), "arm.joints", kind_name)? {
            JointsSpec::Names(names) => names,
            JointsSpec::Count(n) => {
                return self.fail(
                    "arm.joints",
                    format!("is {n}; a URDF arm takes the names of its controlled joints, from the base out"),
                )
            }
        };
        let locked = spec.locked.clone().unwrap_or_default();
        if let Some((name, value)) = locked.iter().find(|(_, v)| !v.is_finite()) {
            return self.fail(
                &format!("arm.locked.{name}"),
                format!("is {value}; expected a finite number"),
            );
        }
        let mut model = match Model::from_urdf_file(&path, controlled, &locked) {
            Ok(model) => model,
            Err(e) => return self.fail("arm", e.to_string()),
        };
        if let Some(gravity) = spec.gravity {
            model.set_gravity([0.0, 0.0, -self.finite(gravity, "arm.gravity")?]);
        }
        let n = model.joints.len();
        Ok(UrdfArm::new(model, Disturbance::none(n)))
    }

    fn planar_arm(&self, spec: &ArmSpec) -> Checked<PlanarArm> {
        let kind_name = match spec.kind {
            ArmKind::TwoLink => "two-link",
            ArmKind::Planar => "planar",
            ArmKind::Tapered | ArmKind::Urdf => "tapered",
        };
        self.refuse_present(&spec.file, "arm.file", kind_name)?;
        self.refuse_present(&spec.locked, "arm.locked", kind_name)?;
        let tapered_fields = [
            (spec.joints.as_ref().map(|_| 0.0), "arm.joints"),
            (spec.base_mass, "arm.base_mass"),
            (spec.mass_ratio, "arm.mass_ratio"),
            (spec.base_length, "arm.base_length"),
            (spec.length_ratio, "arm.length_ratio"),
            (spec.rotor_inertia, "arm.rotor_inertia"),
        ];
        let mut arm = match spec.kind {
            ArmKind::TwoLink => {
                self.refuse_present(&spec.links, "arm.links", kind_name)?;
                for (value, key) in tapered_fields {
                    self.refuse_present(&value, key, kind_name)?;
                }
                PlanarArm::section7()
            }
            ArmKind::Planar => {
                for (value, key) in tapered_fields {
                    self.refuse_present(&value, key, kind_name)?;
                }
                let links = self.required(spec.links.as_ref(), "arm.links", kind_name)?;
                if links.is_empty() {
                    return self.fail("arm.links", "is empty; expected at least one link");
                }
                let links = links
                    .iter()
                    .enumerate()
                    .map(|(i, link)| self.link(link, &format!("arm.links[{i}]")))
                    .collect::<Checked<Vec<Link>>>()?;
                PlanarArm {
                    disturbance: Disturbance::none(links.len()),
                    links,
                    gravity: 9.81,
                }
            }
            ArmKind::Tapered | ArmKind::Urdf => {
                self.refuse_present(&spec.links, "arm.links", kind_name)?;
                let joints = match self.required(spec.joints.as_ref(), "arm.joints", kind_name)? {
                    JointsSpec::Count(n) => *n,
                    JointsSpec::Names(_) => {
                        return self.fail(
                            "arm.joints",
                            "is a list of names; kind = \"tapered\" takes a number of joints",
                        )
                    }
                };
                if joints == 0 {
                    return self.fail("arm.joints", "is 0; expected at least 1");
                }
                let get = |value: Option<f64>, key: &str| {
                    self.positive(self.required(value, key, kind_name)?, key)
                };
                PlanarArm::tapered(
                    joints,
                    get(spec.base_mass, "arm.base_mass")?,
                    get(spec.mass_ratio, "arm.mass_ratio")?,
                    get(spec.base_length, "arm.base_length")?,
                    get(spec.length_ratio, "arm.length_ratio")?,
                    self.finite(spec.rotor_inertia.unwrap_or(0.0), "arm.rotor_inertia")?,
                )
            }
        };
        if let Some(gravity) = spec.gravity {
            arm.gravity = self.finite(gravity, "arm.gravity")?;
        }
        Ok(arm)
    }

    fn link(&self, spec: &LinkSpec, key: &str) -> Checked<Link> {
        let mass = self.positive(spec.mass, &format!("{key}.mass"))?;
        let length = self.positive(spec.length, &format!("{key}.length"))?;
        let mut link = Link::rod(mass, length, spec.rotor_inertia);
        if spec.rotor_inertia < 0.0 || !spec.rotor_inertia.is_finite() {
            return self.fail(
                &format!("{key}.rotor_inertia"),
                format!("is {}; expected a finite number >= 0", spec.rotor_inertia),
            );
        }
        if let Some(center) = spec.center_of_mass {
            link.center_of_mass = self.finite(center, &format!("{key}.center_of_mass"))?;
        }
        if let Some(inertia) = spec.inertia {
            link.inertia = self.positive(inertia, &format!("{key}.inertia"))?;
        }
        Ok(link)
    }

    fn disturbance(&self, spec: DisturbanceSpec, n: usize) -> Checked<Disturbance> {
        let mut disturbance = Disturbance::growing(
            self.vector(spec.amplitudes, n, "disturbance.amplitudes")?,
            self.finite(spec.growth_rate, "disturbance.growth_rate")?,
            self.finite(spec.growth_power, "disturbance.growth_power")?,
        );
        if spec.growth_rate < 0.0 {
            return self.fail(
                "disturbance.growth_rate",
                format!(
                    "is {}; expected >= 0 (1 + rate t must stay positive)",
                    spec.growth_rate
                ),
            );
        }
        if let Some(frequencies) = spec.frequencies {
            disturbance.frequencies = self.vector(frequencies, n, "disturbance.frequencies")?;
        }
        if let Some(phases) = spec.phases {
            disturbance.phases = self.vector(phases, n, "disturbance.phases")?;
        }
        disturbance.position_coupling =
            self.finite(spec.position_coupling, "disturbance.position_coupling")?;
        Ok(disturbance)
    }

    fn trajectory(&self, spec: TrajectorySpec, n: usize, horizon: f64) -> Checked<Trajectory> {
        let key = |field: &str| format!("trajectory.{field}");
        let sines_only = [
            (&spec.offsets, "offsets"),
            (&spec.amplitudes, "amplitudes"),
            (&spec.frequencies, "frequencies"),
            (&spec.phases, "phases"),
        ];
        let motion_only = [(&spec.start, "start"), (&spec.goal, "goal")];
        let scalar_motion_only = [(&spec.t_start, "t_start"), (&spec.duration, "duration")];
        let kind = match spec.kind {
            TrajectoryKind::Sines => "sines",
            TrajectoryKind::PointToPoint => "point-to-point",
            TrajectoryKind::Csv => "csv",
        };
        let refuse = |fields: &[(&Option<Vec<f64>>, &str)]| -> Checked<()> {
            for (value, field) in fields {
                self.refuse_present(value, &key(field), kind)?;
            }
            Ok(())
        };
        let refuse_motion = || -> Checked<()> {
            refuse(&motion_only)?;
            for (value, field) in scalar_motion_only {
                self.refuse_present(value, &key(field), kind)?;
            }
            self.refuse_present(&spec.profile, &key("profile"), kind)
        };
        match spec.kind {
            TrajectoryKind::Sines => {
                refuse_motion()?;
                self.refuse_present(&spec.file, &key("file"), kind)?;
                let amplitudes =
                    self.required(spec.amplitudes.clone(), &key("amplitudes"), kind)?;
                let frequencies =
                    self.required(spec.frequencies.clone(), &key("frequencies"), kind)?;
                Ok(Trajectory::Sines(Sinusoids {
                    offsets: self.vector(
                        spec.offsets.clone().unwrap_or(vec![0.0; n]),
                        n,
                        &key("offsets"),
                    )?,
                    amplitudes: self.vector(amplitudes, n, &key("amplitudes"))?,
                    frequencies: self.vector(frequencies, n, &key("frequencies"))?,
                    phases: self.vector(
                        spec.phases.clone().unwrap_or(vec![0.0; n]),
                        n,
                        &key("phases"),
                    )?,
                }))
            }
            TrajectoryKind::PointToPoint => {
                refuse(&sines_only)?;
                self.refuse_present(&spec.file, &key("file"), kind)?;
                let start = self.required(spec.start.clone(), &key("start"), kind)?;
                let goal = self.required(spec.goal.clone(), &key("goal"), kind)?;
                let duration = self.required(spec.duration, &key("duration"), kind)?;
                Ok(Trajectory::PointToPoint(PointToPoint {
                    start: self.vector(start, n, &key("start"))?,
                    goal: self.vector(goal, n, &key("goal"))?,
                    t_start: self.finite(spec.t_start.unwrap_or(0.0), &key("t_start"))?,
                    duration: self.positive(duration, &key("duration"))?,
                    profile: spec.profile.unwrap_or_default(),
                }))
            }
            TrajectoryKind::Csv => {
                refuse(&sines_only)?;
                refuse_motion()?;
                let file = self.required(spec.file.clone(), &key("file"), kind)?;
                self.csv_trajectory(&file, n, horizon)
                    .map(Trajectory::Sampled)
            }
        }
    }

    /// `t, q_d[1], ..., q_d[n]` per line; a first line that is not numbers is a header.
    fn csv_trajectory(&self, file: &Path, n: usize, horizon: f64) -> Checked<Sampled> {
        let key = "trajectory.file";
        let path = match self.path.parent() {
            Some(folder) if file.is_relative() => folder.join(file),
            _ => file.to_path_buf(),
        };
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) => return self.fail(key, format!("cannot read {}: {e}", path.display())),
        };
        let (mut times, mut rows) = (Vec::new(), Vec::new());
        for (index, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let numbers: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
            let numbers = match numbers {
                Ok(numbers) => numbers,
                Err(_) if times.is_empty() && rows.is_empty() && index == 0 => continue,
                Err(_) => {
                    return self.fail(
                        key,
                        format!(
                            "{} line {}: {line:?} is not all numbers",
                            path.display(),
                            index + 1
                        ),
                    )
                }
            };
            if numbers.len() != n + 1 {
                return self.fail(
                    key,
                    format!(
                        "{} line {}: {} values; expected {} (t, then one per joint of the arm's {n})",
                        path.display(),
                        index + 1,
                        numbers.len(),
                        n + 1
                    ),
                );
            }
            if let Some(bad) = numbers.iter().find(|x| !x.is_finite()) {
                return self.fail(
                    key,
                    format!("{} line {}: {bad} is not finite", path.display(), index + 1),
                );
            }
            times.push(numbers[0]);
            rows.push(numbers[1..].to_vec());
        }
        let sampled = match Sampled::new(times, rows) {
            Ok(sampled) => sampled,
            Err(reason) => return self.fail(key, format!("{}: {reason}", path.display())),
        };
        let (first, last) = sampled.span();
        if first > 0.0 || last < horizon {
            return self.fail(
                key,
                format!(
                    "{} spans t = {first} to {last} s; the run needs 0 to {horizon} s",
                    path.display()
                ),
            );
        }
        Ok(sampled)
    }

    fn set_parameter(
        &self,
        parameters: &mut Parameters,
        name: &str,
        text: &ParameterText,
    ) -> Checked<()> {
        let key = format!("controller.{name}");
        let Some(field) = Field::all().find(|f| f.name() == name) else {
            let names: Vec<&str> = Field::all().map(|f| f.name()).collect();
            return self.fail(
                &key,
                format!("unknown parameter; expected one of {}", names.join(", ")),
            );
        };
        let value = match (field.is_integer(), text) {
            (true, ParameterText::Integer(i)) => match i32::try_from(*i) {
                Ok(i) => Value::Integer(i),
                Err(_) => return self.fail(&key, format!("{i} is out of the Integer range")),
            },
            (true, ParameterText::Real(x)) => {
                return self.fail(
                    &key,
                    format!("is {x}; expected a whole number (an Integer parameter)"),
                )
            }
            (true, ParameterText::Name(word)) => match choice_code(field, word) {
                Some(code) => Value::Integer(code),
                None => {
                    return self.fail(
                        &key,
                        format!(
                            "{word:?} is not a choice of {name}; expected {}",
                            choice_names(field)
                        ),
                    )
                }
            },
            (false, ParameterText::Integer(i)) => Value::Real(*i as f64),
            (false, ParameterText::Real(x)) => Value::Real(*x),
            (false, ParameterText::Name(word)) => {
                return self.fail(&key, format!("is {word:?}; expected a number"))
            }
        };
        parameters::set(parameters, field, value)
            .or_else(|error| self.fail(&key, error.to_string()))
    }
}

/// The words a file may use for the Integer choices, by code.
fn choices(field: Field) -> &'static [&'static str] {
    match field {
        Field::InertiaEstimate => &["scalar", "model", "packaged"],
        Field::Discretization => &["implicit", "explicit", "predictive", "inferred"],
        Field::AccelerationSource => &["input", "differentiator", "step-means", "inferred"],
        Field::ReferenceDerivatives => &["input", "estimated"],
        Field::AccelerationTiming => &["current", "previous-torque", "inferred"],
        Field::JumpEstimate => &["inertia", "identified"],
        Field::TorqueOutput => &["reached", "held-mean", "step-mean", "inferred"],
        _ => &[],
    }
}

fn choice_code(field: Field, word: &str) -> Option<i32> {
    choices(field)
        .iter()
        .position(|c| *c == word)
        .map(|i| i as i32)
}

fn choice_names(field: Field) -> String {
    let words = choices(field);
    if words.is_empty() {
        "a whole number".into()
    } else {
        words
            .iter()
            .enumerate()
            .map(|(code, word)| format!("\"{word}\" (or {code})"))
            .collect::<Vec<_>>()
            .join(" or ")
    }
}
