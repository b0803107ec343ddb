//! The runs behind the tables: a scenario file of the repository (or the
//! scenario `examples/urdf/scenario.py` prints for a real arm) with some of
//! its keys set, run by the tool as `simulate` runs it, or written as an SSP
//! file and run by the Rust master or fmpy's SSP runner.

use finite_time_controller::cli::packaged_run;
use finite_time_controller::cosimulation::{through_ssp, write_system, FmiVersion};
use finite_time_controller::scenario::Scenario;
use ftc_master::Coupling;
use ftc_sim::{StepSchedule, Trace};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// Where a run's scenario comes from.
#[derive(Clone, Copy)]
pub enum Base {
    /// A scenario file, relative to the repository.
    File(&'static str),
    /// A scenario file with the keys of a TOML text set.
    FileWith(&'static str, &'static str),
    /// The scenario of a real arm (`panda`, `ur5`), as `examples/urdf/scenario.py` prints it.
    Urdf(&'static str),
}

/// What the tables quote of a run.
#[derive(Clone, Copy, Debug)]
pub struct Figures {
    /// `max ||e||` over the second half.
    pub late: f64,
    /// `max ||e||` over [4 s, 6 s].
    pub from_four: f64,
    /// `max ||e||` over the run.
    pub peak: f64,
    /// The largest change of the torque in one step, N m.
    pub step: f64,
    /// The same after the first 10 ms, once the FMU has inferred its
    /// coupling.
    pub settled_step: f64,
    /// The torque's total variation, N m.
    pub variation: f64,
}

/// s: when the FMU has inferred its coupling, and a torque step counts as
/// settled.
const SETTLED: f64 = 0.01;

impl Figures {
    /// The figures of `trace`, a run of `duration` seconds.
    fn of(trace: &Trace, duration: f64) -> Figures {
        let summary = trace.summary();
        Figures {
            late: trace.max_error_after(duration / 2.0),
            from_four: trace.max_error_after(4.0),
            peak: summary.peak_error,
            step: summary.max_torque_step,
            settled_step: trace.largest_torque_step_after(SETTLED),
            variation: summary.total_variation,
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

fn base_text(base: Base) -> Result<(String, PathBuf), String> {
    match base {
        Base::File(relative) | Base::FileWith(relative, _) => {
            let path = root().join(relative);
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok((text, path))
        }
        Base::Urdf(robot) => {
            let script = root().join("examples/urdf/scenario.py");
            let output = Command::new(python())
                .arg(&script)
                .arg(robot)
                .output()
                .map_err(|e| format!("cannot run {}: {e}", script.display()))?;
            if !output.status.success() {
                return Err(format!(
                    "{} {robot}: {}",
                    script.display(),
                    String::from_utf8_lossy(&output.stderr)
                ));
            }
            let text = String::from_utf8_lossy(&output.stdout).into_owned();
            Ok((text, root().join(format!("examples/urdf/{robot}.toml"))))
        }
    }
}

fn merge(into: &mut toml::Table, from: toml::Table) {
    for (key, value) in from {
        match (into.get_mut(&key), value) {
            (Some(toml::Value::Table(inner)), toml::Value::Table(value)) => merge(inner, value),
            (_, value) => {
                into.insert(key, value);
            }
        }
    }
}

/// The scenario of `base` with the keys of the TOML text `set` set, and
/// the scenario file that says it.
pub fn scenario(base: Base, set: &str) -> Result<(Scenario, String), String> {
    let (text, path) = base_text(base)?;
    let parsed = if path.extension().is_some_and(|ext| ext == "json") {
        serde_json::from_str(&text).map_err(|e| e.to_string())
    } else {
        toml::from_str(&text).map_err(|e| e.to_string())
    };
    let mut table: toml::Table = parsed.map_err(|e| format!("{}: {e}", path.display()))?;
    let keys = match base {
        Base::FileWith(_, keys) => keys,
        _ => "",
    };
    for set in [keys, set] {
        let overrides: toml::Table = toml::from_str(set).map_err(|e| format!("{set:?}: {e}"))?;
        merge(&mut table, overrides);
    }
    let merged = toml::to_string(&table).map_err(|e| e.to_string())?;
    let scenario = Scenario::parse(&merged, "toml", &path).map_err(|e| e.to_string())?;
    Ok((scenario, merged))
}

type Cache = Mutex<BTreeMap<String, Result<Figures, String>>>;

fn cache() -> &'static Cache {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    CACHE.get_or_init(Default::default)
}

fn cached(
    key: String,
    compute: impl FnOnce() -> Result<Result<Figures, String>, String>,
) -> Result<Result<Figures, String>, String> {
    if let Some(figures) = cache().lock().expect("no run panics").get(&key) {
        return Ok(figures.clone());
    }
    let figures = compute()?;
    cache()
        .lock()
        .expect("no run panics")
        .insert(key, figures.clone());
    Ok(figures)
}

/// The figures of the scenario run as `simulate` runs it; the inner error
/// is the run's own (a divergence, a refused input), the outer one a
/// scenario that cannot be run.
pub fn simulated(base: Base, set: &str) -> Result<Result<Figures, String>, String> {
    let (scenario, key) = scenario(base, set)?;
    cached(key, || {
        let duration = scenario.config.duration;
        Ok(packaged_run(&scenario, None, FmiVersion::Two)?
            .map(|trace| Figures::of(&trace, duration)))
    })
}

fn printed(stdout: &str, label: &str) -> Result<f64, String> {
    stdout
        .lines()
        .find_map(|line| line.strip_prefix(label))
        .and_then(|value| value.trim().parse().ok())
        .ok_or_else(|| format!("no {label:?} line in:\n{stdout}"))
}

/// The scenario's SSP file, as `package --system` writes it, in a temporary
/// folder.
fn system_file(scenario: &Scenario) -> Result<(tempfile::TempDir, PathBuf), String> {
    let folder = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    let path = folder.path().join("system.ssp");
    write_system(scenario, Path::new("."), &path)?;
    Ok((folder, path))
}

/// The scenario's SSP file run by the Rust master in `coupling` order at its
/// scenario's step.
pub fn rust_ssp(base: Base, set: &str, coupling: Coupling) -> Result<Figures, String> {
    let (scenario, _) = scenario(base, set)?;
    let (_folder, path) = system_file(&scenario)?;
    let StepSchedule::Fixed(h) = scenario.config.steps else {
        return Err("an SSP file runs on one fixed step".into());
    };
    let trace = through_ssp(&path, coupling, h)?;
    Ok(Figures::of(&trace, scenario.config.duration))
}

/// `max ||e||` on [3, 6] s and the largest torque step of the scenario's SSP
/// file run by fmpy's SSP runner (`tests/python/fmpy_ssp.py`).
pub fn fmpy_ssp(base: Base, set: &str) -> Result<Figures, String> {
    let stdout = python_ssp(&python(), "fmpy_ssp.py", base, set)?;
    printed_figures(&stdout)
}

/// A run of cofmpy (`tests/python/cofmpy_ssp.py`, in the environment
/// `tests/install.sh` makes for it): its figures, `max ||q(t) - q_d(t + h)||`
/// on [3, 6] s (the reference cofmpy hands the controller).
pub struct CofmpyRun {
    pub figures: Figures,
    pub ahead: f64,
}

/// The scenario's SSP file's FMUs coupled by cofmpy.
pub fn cofmpy_ssp(base: Base, set: &str) -> Result<CofmpyRun, String> {
    let interpreter = std::env::var("COFMPY_PYTHON").unwrap_or_else(|_| {
        root()
            .join("target/cofmpy/bin/python")
            .display()
            .to_string()
    });
    let stdout = python_ssp(&interpreter, "cofmpy_ssp.py", base, set)?;
    Ok(CofmpyRun {
        figures: Figures {
            settled_step: printed(&stdout, "largest torque step after 10 ms:")?,
            ..printed_figures(&stdout)?
        },
        ahead: printed(&stdout, "largest ||q(t) - q_d(t + h)|| on [3, 6] s:")?,
    })
}

fn printed_figures(stdout: &str) -> Result<Figures, String> {
    Ok(Figures {
        late: printed(stdout, "largest ||e|| on [3, 6] s:")?,
        from_four: f64::NAN,
        peak: f64::NAN,
        step: printed(stdout, "largest torque step:")?,
        settled_step: f64::NAN,
        variation: f64::NAN,
    })
}

/// What `script` of `tests/python` printed, run by `interpreter` on the
/// scenario's SSP file.
fn python_ssp(interpreter: &str, script: &str, base: Base, set: &str) -> Result<String, String> {
    let (_folder, path) = system_file(&scenario(base, set)?.0)?;
    let script = root().join("tests/python").join(script);
    let output = Command::new(interpreter)
        .arg(&script)
        .arg(&path)
        .output()
        .map_err(|e| format!("cannot run {interpreter} {}: {e}", script.display()))?;
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    if !output.status.success() {
        return Err(format!(
            "{}: {stdout}{}",
            script.display(),
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    Ok(stdout)
}
