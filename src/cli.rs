//! The command line: the main job by default, and `package`, `simulate`,
//! `compare`, `bounds`. Each command returns the text to print.

use crate::compare::{self, Run, CONTROLLERS};
use crate::cosimulation::{
    controller_fmu_for, plant_package, write_system, ControllerFmu, FmiVersion,
};
use crate::demo;
use crate::report::{self, Quantity};
use crate::scenario::{Arm, Master, Scenario};
use crate::worker;
use clap::{Args, Parser, Subcommand, ValueEnum};
use ftc_dynamics::{ChainDefinition, STANDARD_GRAVITY};
use ftc_master::fmi3::Fmu3;
use ftc_master::Fmu;
use ftc_packaging::binaries::PlatformBinary;
use ftc_sim::bounds;
use ftc_sim::plant::{Disturbance, PlanarArm, Plant};
use ftc_sim::urdf::UrdfArm;
use ftc_sim::Trace;
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Parser)]
#[command(
    name = "finite-time-controller",
    version,
    about = "Finite-time robust trajectory tracking for robot manipulators, as an FMI 2.0 co-simulation FMU",
    long_about = "Without a command: package the 2-joint FMU, co-simulate it with the built-in \
                  2-DOF arm (docs/law.md section 7), print the table and write CSV and plots."
)]
pub struct Cli {
    /// Folder for the main job's time series and plots.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write the controller FMU for N joints (with --urdf, for a URDF arm
    /// with its nominal model packaged in it), with --plant the arm FMU of a
    /// scenario's arm, with --trajectory its reference as an FMU, or with
    /// --system the SSP file of a scenario.
    Package {
        /// Number of joints.
        #[arg(long, default_value_t = 2)]
        dof: usize,
        /// Package this URDF file as the FMU's nominal model (inertia_estimate
        /// = 2: the FMU computes M_hat and F_hat itself), with --joints.
        #[arg(long, value_name = "FILE", conflicts_with_all = ["dof", "plant", "system"])]
        urdf: Option<PathBuf>,
        /// With --urdf: the controlled joints, from the base out: NAME,NAME,...
        #[arg(long, requires = "urdf")]
        joints: Option<String>,
        /// With --urdf: a joint that is not controlled, held at a value
        /// (NAME=VALUE, rad or m); the others are held at 0. Repeat for each.
        #[arg(long = "lock", value_name = "NAME=VALUE", requires = "urdf")]
        locks: Vec<String>,
        /// With --urdf: the nominal model's masses and inertias relative to the
        /// file's, for every body (S) or body by body (S1,S2,...).
        #[arg(long, value_name = "S", requires = "urdf")]
        mass_scale: Option<String>,
        /// With --urdf: gravity, m/s^2, along the base's -z.
        #[arg(long, default_value_t = 9.81, requires = "urdf")]
        gravity: f64,
        /// Where to write the .fmu [default: out/FiniteTimeController.fmu, or
        /// out/ArmPlant.fmu with --plant, out/JointTrajectory.fmu with
        /// --trajectory, or out/SCENARIO.ssp with --system].
        #[arg(long, value_name = "PATH")]
        out: Option<PathBuf>,
        /// Write the controller FMU this scenario's runs use: for its number
        /// of joints, with its nominal model packaged when it says
        /// inertia_estimate = "packaged".
        #[arg(long = "controller-for", value_name = "SCENARIO", conflicts_with_all = ["dof", "urdf", "binaries"])]
        controller_for: Option<PathBuf>,
        /// Write the arm FMU (ArmPlant) of this scenario's arm, initial state
        /// and sub-steps instead of the controller.
        #[arg(long, value_name = "SCENARIO", conflicts_with_all = ["dof", "binaries"])]
        plant: Option<PathBuf>,
        /// Write the trajectory FMU of this scenario's reference instead: it
        /// outputs q_d and its first three derivatives at its time.
        #[arg(long, value_name = "SCENARIO", conflicts_with_all = ["dof", "binaries", "plant"])]
        trajectory: Option<PathBuf>,
        /// Write the SSP file of this scenario instead: the controller, arm and
        /// trajectory FMUs, their connections, the controller's parameters (one
        /// file for every master: the FMU infers how it is coupled), and the
        /// communication step.
        #[arg(long, value_name = "SCENARIO", conflicts_with_all = ["dof", "binaries", "plant", "trajectory"])]
        system: Option<PathBuf>,
        /// A binary of the controller built elsewhere, for a platform the tool
        /// has none for: linux64=, aarch64-linux= (a .so), win64= (a .dll) or
        /// darwin64=PATH (a .dylib, one architecture or universal). Repeat for each.
        #[arg(long = "binary", value_name = "PLATFORM=PATH")]
        binaries: Vec<String>,
        /// The FMI version of the controller FMU: 3 writes
        /// FiniteTimeController3.fmu, whose number of joints is its structural
        /// parameter n, which the master sets in Configuration Mode (with
        /// --urdf or --controller-for a packaged nominal model, n is fixed at
        /// its joints).
        #[arg(long, value_enum, default_value_t = FmiVersion::Two,
              conflicts_with_all = ["dof", "plant", "trajectory", "system", "binaries"])]
        fmi: FmiVersion,
        /// With --fmi 3: declare every per-joint variable element by element
        /// (`q[1]`, `q[2]`, ...) for N joints, n fixed at N, for FMI 3.0 masters
        /// that read arrays as scalars (OMSimulator, fmi-sim).
        #[arg(long, value_name = "N", conflicts_with_all = ["dof", "urdf", "controller_for", "plant", "trajectory", "system", "binaries"])]
        scalars: Option<usize>,
    },
    /// Print the FMU's modelDescription.xml for N joints, or its variable table
    /// in Markdown.
    Describe {
        /// Number of joints.
        #[arg(long, default_value_t = 2)]
        dof: usize,
        /// The variable table instead of the description.
        #[arg(long)]
        variables: bool,
    },
    /// Run a scenario file through the FMU.
    Simulate {
        #[command(flatten)]
        run: ScenarioRun,
        /// Print one JSON object instead (status, the FMU's error message if
        /// the run failed, the summary, the largest ||e|| over the second half
        /// of the run, the wall time), for scripts and campaign workers;
        /// nothing is written under --out.
        #[arg(long)]
        json: bool,
        /// The FMI version of the controller FMU the law runs through (3: the
        /// FMI 3.0 FMU, its n set in Configuration Mode, in the tool's loop).
        #[arg(long, value_enum, default_value_t = FmiVersion::Two)]
        fmi: FmiVersion,
    },
    /// Run scenarios read from standard input, one JSON object a line, and
    /// answer each with the line `simulate --json` prints for it, until the
    /// input ends: a campaign's worker. The FMUs are loaded once, and no
    /// archive is written or read per run.
    Worker {
        /// The controller FMU every run goes through, instead of one packaged
        /// for each run's arm (once for each kind of arm).
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// The FMI version of the controller FMU.
        #[arg(long, value_enum, default_value_t = FmiVersion::Two)]
        fmi: FmiVersion,
    },
    /// Run a scenario with this law and every baseline controller.
    Compare(ScenarioRun),
    /// Estimate the bounds the law needs for a built-in arm (or a scenario's),
    /// and print a `[controller]` table that uses them.
    Bounds {
        /// The built-in arm.
        #[arg(long, value_enum, default_value_t = BuiltInArm::TwoLink)]
        arm: BuiltInArm,
        /// The number of joints of the tapered arm (default 3), or with --urdf
        /// the controlled joints, from the base out: NAME,NAME,...
        #[arg(long)]
        joints: Option<String>,
        /// Take the arm (and disturbance) from this scenario instead.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Take the arm from this URDF file (with --joints); no disturbance.
        #[arg(long, value_name = "FILE", conflicts_with = "scenario")]
        urdf: Option<PathBuf>,
        /// With --urdf: a joint that is not controlled, held at a value
        /// (NAME=VALUE, rad or m); the others are held at 0. Repeat for each.
        #[arg(long = "lock", value_name = "NAME=VALUE", requires = "urdf")]
        locks: Vec<String>,
        /// A nominal model of the arm for `rho_model`: every body's mass and
        /// inertia times S, or body i's times S_i (S or S1,S2,...).
        #[arg(long, value_name = "S")]
        mass_scale: Option<String>,
        /// Print one JSON object with the `[controller]` values instead of the report.
        #[arg(long)]
        json: bool,
        /// Random configurations sampled.
        #[arg(long, default_value_t = 2000)]
        samples: usize,
        /// Factor by which every sampled bound is widened.
        #[arg(long, default_value_t = 1.2)]
        margin: f64,
        /// The disturbance bound holds on [0, horizon] s.
        #[arg(long, default_value_t = 6.0)]
        horizon: f64,
    },
}

/// What `simulate` and `compare` run, and where they write.
#[derive(Debug, Args)]
pub struct ScenarioRun {
    /// The scenario (.toml or .json).
    #[arg(long)]
    pub scenario: PathBuf,
    /// An FMU to use instead of packaging one for the scenario's arm.
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Folder for the results (a subfolder named after the scenario file).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BuiltInArm {
    /// The 2-DOF vertical arm of docs/law.md section 7.
    TwoLink,
    /// Rods shrinking from the base: 3 kg, 0.45 m, ratios 0.8 and 0.9.
    Tapered,
}

/// Runs one command line.
pub fn run(cli: Cli) -> Result<String, String> {
    match cli.command {
        None => demo::run(&cli.out),
        Some(Command::Package {
            scalars: Some(_),
            fmi: FmiVersion::Two,
            ..
        }) => Err(
            "--scalars declares the FMI 3.0 FMU's variables element by element; add --fmi 3".into(),
        ),
        Some(Command::Package {
            out,
            fmi: FmiVersion::Three,
            scalars: Some(n),
            ..
        }) => {
            let out = out.unwrap_or_else(|| ftc_packaging::default_fmu3_scalars_path(n));
            ftc_packaging::write_file(&out, &ftc_packaging::controller_fmu3_scalars(n)?)?;
            Ok(format!(
                "wrote {} (FMI 3.0, every variable a scalar, n fixed at {n} joints; {})\n",
                out.display(),
                binaries_for(FmiVersion::Three)
            ))
        }
        Some(Command::Package {
            out,
            fmi: FmiVersion::Three,
            urdf: None,
            controller_for: None,
            ..
        }) => {
            let out = out.unwrap_or_else(ftc_packaging::default_fmu3_path);
            ftc_packaging::write_file(&out, &ftc_packaging::controller_fmu3()?)?;
            Ok(format!(
                "wrote {} (FMI 3.0; n = {} joints until the master sets n in Configuration Mode; {})\n",
                out.display(),
                ftc_fmu::fmi3::DEFAULT_DOF,
                binaries_for(FmiVersion::Three)
            ))
        }
        Some(Command::Package {
            out,
            system: Some(scenario_path),
            ..
        }) => {
            let scenario = Scenario::load(&scenario_path).map_err(|e| e.to_string())?;
            let out = out.unwrap_or_else(|| {
                let stem = scenario_path.file_stem().unwrap_or_default();
                Path::new("out").join(stem).with_extension("ssp")
            });
            write_system(&scenario, Path::new("."), &out)
                .map_err(|e| format!("{}: {e}", scenario_path.display()))?;
            Ok(format!(
                "wrote {} (controller, arm and trajectory FMUs of {}, {} joints; {})\n",
                out.display(),
                scenario_path.display(),
                scenario.dof(),
                binaries_for(FmiVersion::Two)
            ))
        }
        Some(Command::Package {
            out,
            plant: Some(scenario_path),
            ..
        }) => {
            let scenario = Scenario::load(&scenario_path).map_err(|e| e.to_string())?;
            let out = out.unwrap_or_else(ftc_packaging::default_plant_path);
            ftc_packaging::write_plant_fmu(&plant_package(&scenario), Path::new("."), &out)?;
            Ok(format!(
                "wrote {} (the arm of {}, {} joints; {})\n",
                out.display(),
                scenario_path.display(),
                scenario.dof(),
                binaries_for(FmiVersion::Two)
            ))
        }
        Some(Command::Package {
            out,
            trajectory: Some(scenario_path),
            ..
        }) => {
            let scenario = Scenario::load(&scenario_path).map_err(|e| e.to_string())?;
            let out = out.unwrap_or_else(ftc_packaging::default_trajectory_path);
            ftc_packaging::write_trajectory_fmu(&scenario.trajectory, &out)?;
            Ok(format!(
                "wrote {} (the reference of {}, {} joints; {})\n",
                out.display(),
                scenario_path.display(),
                scenario.dof(),
                binaries_for(FmiVersion::Two)
            ))
        }
        Some(Command::Package {
            out,
            controller_for: Some(scenario_path),
            fmi,
            ..
        }) => {
            let scenario = Scenario::load(&scenario_path).map_err(|e| e.to_string())?;
            let out = out.unwrap_or_else(|| default_controller_path(fmi));
            ftc_packaging::write_file(&out, &controller_fmu_for(&scenario, fmi)?)?;
            Ok(format!(
                "wrote {} (the controller of {}, {} joints; {})\n",
                out.display(),
                scenario_path.display(),
                scenario.dof(),
                binaries_for(fmi)
            ))
        }
        Some(Command::Package {
            out,
            urdf: Some(path),
            joints,
            locks,
            mass_scale,
            gravity,
            fmi,
            ..
        }) => {
            let mut chain = urdf_chain(&path, joints.as_deref(), &locks)?;
            chain.gravity = gravity;
            if let Some(text) = mass_scale {
                chain.mass_scales = mass_scales(&text, chain.joints.len())?;
            }
            let out = out.unwrap_or_else(|| default_controller_path(fmi));
            let bytes = match fmi {
                FmiVersion::Two => {
                    ftc_packaging::controller_fmu_with_model(&chain, Path::new(""), &[])?
                }
                FmiVersion::Three => {
                    ftc_packaging::controller_fmu3_with_model(&chain, Path::new(""))?
                }
            };
            ftc_packaging::write_file(&out, &bytes)?;
            Ok(format!(
                "wrote {} ({} joints of {}, its nominal model packaged: inertia_estimate = 2; {})\n",
                out.display(),
                chain.joints.len(),
                path.display(),
                binaries_for(fmi)
            ))
        }
        Some(Command::Package {
            dof, out, binaries, ..
        }) => {
            let out = out.unwrap_or_else(ftc_packaging::default_fmu_path);
            let others = binaries
                .iter()
                .map(|given| platform_binary(given))
                .collect::<Result<Vec<_>, _>>()?;
            ftc_packaging::write_fmu_with(dof, &out, &others)?;
            let platforms: Vec<&str> = ftc_packaging::platforms::fmi2_platforms()
                .into_iter()
                .chain(others.iter().map(|o| o.platform.as_str()))
                .collect();
            Ok(format!(
                "wrote {} ({dof} joints; binaries for {})\n",
                out.display(),
                platforms.join(", ")
            ))
        }
        Some(Command::Describe { dof, variables }) => description_text(dof, variables),
        Some(Command::Simulate {
            run,
            json: false,
            fmi,
        }) => simulate(&run, fmi),
        Some(Command::Simulate {
            run,
            json: true,
            fmi,
        }) => simulate_json(&run, fmi),
        Some(Command::Worker { fmu, fmi }) => {
            let mut worker = worker::Worker::new(fmu.as_deref(), fmi)?;
            worker.serve(std::io::stdin().lock(), std::io::stdout().lock())?;
            Ok(String::new())
        }
        Some(Command::Compare(run)) => compare(&run.scenario, run.fmu.as_deref(), &run.out),
        Some(Command::Bounds {
            arm,
            joints,
            scenario,
            urdf,
            locks,
            samples,
            margin,
            horizon,
            mass_scale,
            json,
        }) => {
            let (arm, name) = match (scenario, urdf) {
                (Some(path), _) => {
                    let scenario = Scenario::load(&path).map_err(|e| e.to_string())?;
                    (scenario.arm, format!("the arm of {}", path.display()))
                }
                (None, Some(path)) => {
                    let arm = urdf_arm(&path, joints.as_deref(), &locks)?;
                    let name = format!("{} ({})", arm.model.name, path.display());
                    (Arm::Urdf(Box::new(arm)), name)
                }
                (None, None) => {
                    let (arm, name) = built_in_arm(arm, joints.as_deref())?;
                    (Arm::Planar(arm), name)
                }
            };
            let nominal = match mass_scale {
                Some(text) => Some(arm.with_mass_scales(&mass_scales(&text, arm.plant().dof())?)),
                None => None,
            };
            let request = BoundsRequest {
                samples,
                margin,
                horizon,
                json,
            };
            bounds_report(
                arm.plant(),
                nominal.as_ref().map(Arm::plant),
                &name,
                &request,
            )
        }
    }
}

/// `S` for every one of `n` bodies, or `S1,...,Sn`.
fn mass_scales(text: &str, n: usize) -> Result<Vec<f64>, String> {
    let scales = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|s| s.is_finite() && *s > 0.0)
        })
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(|| format!("--mass-scale {text}: expected numbers > 0"))?;
    match scales.len() {
        1 => Ok(vec![scales[0]; n]),
        len if len == n => Ok(scales),
        len => Err(format!(
            "--mass-scale {text}: {len} scales; expected 1 or one per body ({n})"
        )),
    }
}

/// The chain of a URDF file moved by `joints` (NAME,NAME,...), the others
/// held at their `NAME=VALUE` or 0, under standard gravity.
fn urdf_chain(
    path: &Path,
    joints: Option<&str>,
    locks: &[String],
) -> Result<ChainDefinition, String> {
    let joints = joints
        .ok_or("--urdf needs --joints NAME,NAME,...: the controlled joints, from the base out")?;
    let mut locked = std::collections::BTreeMap::new();
    for lock in locks {
        let parsed = lock
            .split_once('=')
            .and_then(|(name, value)| Some((name.trim(), value.trim().parse::<f64>().ok()?)));
        let Some((name, value)) = parsed.filter(|(_, v)| v.is_finite()) else {
            return Err(format!(
                "--lock {lock}: expected NAME=VALUE with a finite number"
            ));
        };
        locked.insert(name.to_string(), value);
    }
    Ok(ChainDefinition {
        file: path.to_string_lossy().into_owned(),
        joints: joints.split(',').map(|j| j.trim().to_string()).collect(),
        locked,
        gravity: -STANDARD_GRAVITY[2],
        mass_scales: Vec::new(),
        payload: None,
    })
}

/// The arm of a URDF file moved by `joints`, without a disturbance.
fn urdf_arm(path: &Path, joints: Option<&str>, locks: &[String]) -> Result<UrdfArm, String> {
    let model = urdf_chain(path, joints, locks)?
        .load(Path::new(""))
        .map_err(|e| e.to_string())?;
    let n = model.joints.len();
    Ok(UrdfArm::new(model, Disturbance::none(n)))
}

fn built_in_arm(arm: BuiltInArm, joints: Option<&str>) -> Result<(PlanarArm, String), String> {
    let joints = match joints {
        None => 3,
        Some(text) => text
            .parse()
            .map_err(|_| format!("--joints {text}: expected a whole number of joints"))?,
    };
    Ok(match arm {
        BuiltInArm::TwoLink => (PlanarArm::section7(), "the built-in 2-DOF arm".into()),
        BuiltInArm::Tapered => {
            if joints == 0 || joints > ftc_fmu::variables::MAX_DOF {
                return Err(format!(
                    "--joints {joints}: expected 1 to {}",
                    ftc_fmu::variables::MAX_DOF
                ));
            }
            (
                PlanarArm::tapered(joints, 3.0, 0.8, 0.45, 0.9, 0.5),
                format!("the built-in tapered {joints}-link arm"),
            )
        }
    })
}

/// How `bounds` samples and what it prints.
struct BoundsRequest {
    samples: usize,
    margin: f64,
    horizon: f64,
    json: bool,
}

fn bounds_report(
    arm: &dyn Plant,
    nominal: Option<&dyn Plant>,
    name: &str,
    request: &BoundsRequest,
) -> Result<String, String> {
    let &BoundsRequest {
        samples,
        margin,
        horizon,
        json,
    } = request;
    if samples == 0 {
        return Err("--samples 0: expected at least 1".into());
    }
    if !(margin.is_finite() && margin >= 1.0) {
        return Err(format!("--margin {margin}: expected a number >= 1"));
    }
    if !(horizon.is_finite() && horizon > 0.0) {
        return Err(format!("--horizon {horizon}: expected a number > 0"));
    }
    let sampled = bounds::estimate(arm, samples, 7);
    let widened = sampled.with_margin(margin);
    let parameters =
        bounds::parameters_from_bounds(arm, &widened, horizon, &ftc_law::Parameters::default());
    use ftc_law::Parameter::{Alpha1_0, Alpha1_1, LambdaMaxInvM, LambdaMinInvM, C3, C4, C5};
    let controller = [LambdaMinInvM, LambdaMaxInvM, C3, C4, C5, Alpha1_0, Alpha1_1];
    // The spectral norm the law's bound (docs/law.md section 2) is stated in.
    let rho_model =
        nominal.map(|nominal| margin * bounds::nominal_model_rho(arm, nominal, samples, 11));
    if let Some(rho_model) = rho_model.filter(|rho| rho.is_nan() || *rho >= 1.0) {
        return Err(format!(
            "{name}: --mass-scale: the sampled ||M^-1 M_hat - I|| (2-norm, with the margin {margin}) \
             reaches {rho_model:.4}; the law needs rho_model < 1: a nominal model closer to the \
             arm, or mass errors of one sign, bring it down"
        ));
    }
    if json {
        let mut object: serde_json::Map<String, serde_json::Value> = controller
            .iter()
            .map(|&p| (p.name().to_string(), parameters.value(p).into()))
            .collect();
        if let Some(rho_model) = rho_model {
            object.insert(ftc_law::Parameter::RhoModel.name().into(), rho_model.into());
        }
        return Ok(format!("{}\n", serde_json::Value::Object(object)));
    }
    let mut text = String::new();
    let _ = writeln!(
        text,
        "{name}, {} joints, {samples} sampled configurations\n",
        arm.dof()
    );
    let _ = writeln!(text, "| bound | sampled | with margin {margin} |");
    let _ = writeln!(text, "|---|---|---|");
    for (label, raw, used) in [
        (
            "lambda_min_invM",
            sampled.lambda_min_inv_m,
            widened.lambda_min_inv_m,
        ),
        (
            "lambda_max_invM",
            sampled.lambda_max_inv_m,
            widened.lambda_max_inv_m,
        ),
        ("c3", sampled.c3, widened.c3),
        ("c4", sampled.c4, widened.c4),
        ("c5", sampled.c5, widened.c5),
    ] {
        let _ = writeln!(text, "| {label} | {raw:.6} | {used:.6} |");
    }
    let _ = writeln!(
        text,
        "\nscalar estimate mu = {:.4}, rho = {:.4} (the law needs rho < 1)\n",
        parameters.mu(),
        parameters.rho()
    );
    let _ = writeln!(
        text,
        "# paste into a scenario file (disturbance bound over [0, {horizon}] s)"
    );
    if let Some(rho_model) = rho_model {
        let _ = writeln!(
            text,
            "nominal model: ||M^-1 M_hat - I|| (2-norm) up to {:.4} with the margin; \
             inertia_estimate = 1 needs it below 1\n",
            rho_model
        );
    }
    let _ = writeln!(text, "[controller]");
    for parameter in controller {
        let _ = writeln!(
            text,
            "{} = {:.6}",
            parameter.name(),
            parameters.value(parameter)
        );
    }
    if let Some(rho_model) = rho_model {
        let _ = writeln!(
            text,
            "inertia_estimate = \"model\"\nrho_model = {rho_model:.6}"
        );
    }
    Ok(text)
}

/// "binaries for ...": the platforms the FMUs of `version` carry.
fn binaries_for(version: FmiVersion) -> String {
    let platforms = match version {
        FmiVersion::Two => ftc_packaging::platforms::fmi2_platforms(),
        FmiVersion::Three => ftc_packaging::platforms::fmi3_platforms(),
    };
    format!("binaries for {}", platforms.join(", "))
}

/// `PLATFORM=PATH` read and checked.
fn platform_binary(given: &str) -> Result<PlatformBinary, String> {
    let (platform, path) = given.split_once('=').ok_or_else(|| {
        format!("--binary {given}: expected PLATFORM=PATH, e.g. win64=FiniteTimeController.dll")
    })?;
    let bytes =
        std::fs::read(path).map_err(|e| format!("--binary {given}: cannot read {path}: {e}"))?;
    PlatformBinary::checked(platform, bytes, &format!("--binary {given}"))
}

fn description_text(dof: usize, variables: bool) -> Result<String, String> {
    ftc_fmu::variables::check_dof(dof)?;
    Ok(if variables {
        ftc_packaging::documentation::markdown_table()
    } else {
        ftc_fmu::description::model_description(dof).0
    })
}

/// Writes the controller FMU `scenario`'s runs use to `out`.
/// Where the controller FMU of `version` goes unless told otherwise.
fn default_controller_path(version: FmiVersion) -> PathBuf {
    match version {
        FmiVersion::Two => ftc_packaging::default_fmu_path(),
        FmiVersion::Three => ftc_packaging::default_fmu3_path(),
    }
}

/// The FMU given, checked against the scenario's joints, or one packaged for
/// them under `out`.
fn fmu_for(
    scenario: &Scenario,
    given: Option<&Path>,
    out: &Path,
) -> Result<(Fmu, PathBuf), String> {
    let path = match given {
        Some(path) => path.to_path_buf(),
        None => {
            let path = out.join(format!("FiniteTimeController_{}dof.fmu", scenario.dof()));
            ftc_packaging::write_file(&path, &controller_fmu_for(scenario, FmiVersion::Two)?)?;
            path
        }
    };
    let fmu = Fmu::load(&path)?;
    if crate::fmu_controller::joints(&fmu) != scenario.dof() {
        return Err(format!(
            "--fmu {}: the FMU has {} joints, the scenario's arm {}",
            path.display(),
            crate::fmu_controller::joints(&fmu),
            scenario.dof()
        ));
    }
    Ok((fmu, path))
}

/// The arm FMU of the scenario, packaged under `out`, when its master couples
/// a pair of FMUs.
fn arm_fmu_for(scenario: &Scenario, out: &Path) -> Result<Option<(Fmu, PathBuf)>, String> {
    if scenario.master == Master::InProcess {
        return Ok(None);
    }
    let path = out.join(format!("ArmPlant_{}dof.fmu", scenario.dof()));
    ftc_packaging::write_plant_fmu(&plant_package(scenario), Path::new("."), &path)?;
    Ok(Some((Fmu::load(&path)?, path)))
}

fn progress_bar(duration: f64, runs: usize) -> ProgressBar {
    let bar = ProgressBar::new((duration * 1000.0 * runs as f64).ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg:32} [{bar:40}] {percent:>3}% {elapsed_precise}")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar
}

fn scenario_folder(out: &Path, scenario_path: &Path) -> Result<PathBuf, String> {
    let stem = scenario_path
        .file_stem()
        .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
    let folder = out.join(stem);
    std::fs::create_dir_all(&folder)
        .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
    Ok(folder)
}

/// The four plots of a scenario's runs, `<prefix><stem>.svg` and `.png` under
/// `folder`; runs without a sliding variable leave no line in its plot.
fn write_plots(folder: &Path, prefix: &str, runs: &[(&str, &Trace)]) -> String {
    if runs.is_empty() {
        return "no plots: no run finished".into();
    }
    let plots = [
        ("tracking_error", Quantity::ErrorNorm),
        ("tracking_error_per_joint", Quantity::JointError),
        ("torque", Quantity::Torque),
        ("sliding_variable", Quantity::SlidingVariable),
    ];
    let mut written = Vec::new();
    for (stem, quantity) in plots {
        let name = format!("{prefix}{stem}");
        match report::plot(&folder.join(&name), quantity, runs) {
            Ok(_) => written.push(name),
            Err(reason) => return format!("plots not written: {reason}"),
        }
    }
    format!("plots (.svg and .png): {}", written.join(", "))
}

fn describe(scenario: &Scenario, fmu_path: &Path, arm_path: Option<&Path>) -> String {
    let coupling = match (scenario.master, arm_path) {
        (Master::Jacobi, Some(arm)) => format!("with arm FMU {}, Jacobi master", arm.display()),
        (Master::GaussSeidel, Some(arm)) => {
            format!("with arm FMU {}, Gauss-Seidel master", arm.display())
        }
        (Master::DependencyOrder, Some(arm)) => {
            format!("with arm FMU {}, dependency-order master", arm.display())
        }
        _ => "in the tool's loop".into(),
    };
    format!(
        "{}: {} joints, {} s, FMU {} {coupling}\n",
        scenario.name,
        scenario.dof(),
        scenario.config.duration,
        fmu_path.display()
    )
}

/// A run of the scenario's law: its trace, or the run's error; what ran;
/// and how long the FMUs took to instantiate, initialize and step.
struct LawTrace {
    outcome: Result<Trace, String>,
    description: String,
    loop_seconds: f64,
}

/// The scenario's law run through the controller FMU of version `fmi`
/// (`given`, or packaged under `folder`) and, when its master couples a
/// pair, the arm FMU packaged there. An error before the run is the outer one.
fn law_trace(
    scenario: &Scenario,
    given: Option<&Path>,
    folder: &Path,
    fmi: FmiVersion,
    progress: compare::Progress,
) -> Result<LawTrace, String> {
    let arm = arm_fmu_for(scenario, folder)?;
    let arm_fmu = arm.as_ref().map(|(arm, _)| arm);
    let arm_path = arm.as_ref().map(|(_, path)| path.as_path());
    let parameters = &scenario.parameters;
    let timed = |fmu: ControllerFmu, fmu_path: &Path, progress: compare::Progress| {
        let (outcome, loop_seconds) =
            compare::timed_law_run(fmu, arm_fmu, scenario, parameters, progress);
        LawTrace {
            outcome,
            description: describe(scenario, fmu_path, arm_path),
            loop_seconds,
        }
    };
    if fmi == FmiVersion::Three {
        let path = match given {
            Some(path) => path.to_path_buf(),
            None => {
                let path = folder.join(format!("{}.fmu", ftc_fmu::fmi3::description::MODEL_NAME));
                ftc_packaging::write_file(&path, &controller_fmu_for(scenario, fmi)?)?;
                path
            }
        };
        let fmu = Fmu3::load(&path)?;
        return Ok(timed((&fmu).into(), &path, progress));
    }
    let (fmu, fmu_path) = fmu_for(scenario, given, folder)?;
    Ok(timed((&fmu).into(), &fmu_path, progress))
}

fn simulate(run: &ScenarioRun, fmi: FmiVersion) -> Result<String, String> {
    let scenario = Scenario::load(&run.scenario).map_err(|e| e.to_string())?;
    let folder = scenario_folder(&run.out, &run.scenario)?;
    let bar = progress_bar(scenario.config.duration, 1);
    bar.set_message(CONTROLLERS[0]);
    let outcome = law_trace(&scenario, run.fmu.as_deref(), &folder, fmi, &mut |t| {
        bar.set_position((t * 1000.0) as u64)
    });
    bar.finish_and_clear();
    let LawTrace {
        outcome,
        description,
        ..
    } = outcome?;
    let trace = outcome?;
    let csv = folder.join("trace.csv");
    report::write_csv(&csv, &trace)?;
    let label = CONTROLLERS[0];
    let plots = write_plots(&folder, "", &[(label, &trace)]);
    Ok(format!(
        "{description}\n{}{}\nwrote to {}: trace.csv; {plots}\n",
        report::summary_table(&[(label, Ok(trace.summary()))]),
        logged_lines(&trace),
        folder.display()
    ))
}

/// What the FMUs logged during the run, one indented line each after a
/// heading (nothing when they logged nothing).
fn logged_lines(trace: &Trace) -> String {
    if trace.log.is_empty() {
        return String::new();
    }
    let lines: String = trace.log.iter().map(|line| format!("  {line}\n")).collect();
    format!("\nlogged during the run:\n{lines}")
}

/// The scenario's law run through the controller FMU of version `fmi`
/// (`given`, or packaged for the scenario) and, when its master couples a
/// pair, its arm FMU, both packaged into a temporary folder: the trace, or
/// the run's error. An error before the run is the outer one.
pub fn packaged_run(
    scenario: &Scenario,
    given: Option<&Path>,
    fmi: FmiVersion,
) -> Result<Result<Trace, String>, String> {
    Ok(packaged_law_trace(scenario, given, fmi)?.outcome)
}

fn packaged_law_trace(
    scenario: &Scenario,
    given: Option<&Path>,
    fmi: FmiVersion,
) -> Result<LawTrace, String> {
    let folder = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    law_trace(scenario, given, folder.path(), fmi, &mut |_| {})
}

/// `simulate --json`: the FMUs packaged into a temporary folder, the run's
/// outcome as one JSON object (see [`worker::run_object`]).
fn simulate_json(run: &ScenarioRun, fmi: FmiVersion) -> Result<String, String> {
    let start = Instant::now();
    let scenario = Scenario::load(&run.scenario).map_err(|e| e.to_string())?;
    let run = packaged_law_trace(&scenario, run.fmu.as_deref(), fmi)?;
    let object = worker::run_object(&scenario, run.outcome, start, run.loop_seconds);
    Ok(format!("{object}\n"))
}

/// `compare`'s table of the scenario, its FMUs packaged into a temporary
/// folder.
pub fn compare_table(scenario: &Scenario) -> Result<String, String> {
    let folder = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    let (fmu, _) = fmu_for(scenario, None, folder.path())?;
    let arm = arm_fmu_for(scenario, folder.path())?;
    let arm_fmu = arm.as_ref().map(|(arm, _)| arm);
    Ok(compare::table(&compare::compare(
        &fmu,
        arm_fmu,
        scenario,
        &mut |_, _| {},
    )))
}

fn compare(scenario_path: &Path, fmu: Option<&Path>, out: &Path) -> Result<String, String> {
    let scenario = Scenario::load(scenario_path).map_err(|e| e.to_string())?;
    let folder = scenario_folder(out, scenario_path)?;
    let (fmu, fmu_path) = fmu_for(&scenario, fmu, &folder)?;
    let arm = arm_fmu_for(&scenario, &folder)?;
    let duration = scenario.config.duration;
    let bar = progress_bar(duration, CONTROLLERS.len());
    let arm_fmu = arm.as_ref().map(|(arm, _)| arm);
    let runs: Vec<Run> = compare::compare(&fmu, arm_fmu, &scenario, &mut |run, t| {
        bar.set_message(CONTROLLERS[run]);
        bar.set_position(((run as f64 * duration + t) * 1000.0) as u64);
    });
    bar.finish_and_clear();
    let table = compare::table(&runs);
    let table_path = folder.join("compare.md");
    std::fs::write(&table_path, &table)
        .map_err(|e| format!("cannot write {}: {e}", table_path.display()))?;
    let finished: Vec<(&str, &Trace)> = runs
        .iter()
        .filter_map(|run| run.outcome.as_ref().ok().map(|t| (run.label.as_str(), t)))
        .collect();
    for (k, (_, trace)) in finished.iter().enumerate() {
        report::write_csv(&folder.join(format!("compare_{k}.csv")), trace)?;
    }
    let plots = write_plots(&folder, "compare_", &finished);
    let legend: Vec<String> = finished
        .iter()
        .enumerate()
        .map(|(k, (label, _))| format!("compare_{k}.csv = {label}"))
        .collect();
    Ok(format!(
        "{}\n{table}\nwrote to {}: compare.md, {}; {plots}\n",
        describe(
            &scenario,
            &fmu_path,
            arm.as_ref().map(|(_, path)| path.as_path())
        ),
        folder.display(),
        legend.join(", ")
    ))
}
