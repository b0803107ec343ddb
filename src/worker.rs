//! `worker`: scenarios in on standard input, one JSON object a line, each
//! answered on standard output with the object `simulate --json` prints for
//! it. What a worker's runs share is done once: the controller FMU is loaded
//! once (the one given, or one per distinct packaged controller), and the arm
//! FMU is unpacked once into the worker's folder, where each run rewrites the
//! arm's package beside the library, which stays loaded. No archive is
//! written or read per run.

use crate::compare;
use crate::cosimulation::{
    controller_fmu_for, packaged_chain, plant_package, ControllerFmu, FmiVersion,
};
use crate::scenario::{Master, Scenario};
use ftc_master::fmi3::Fmu3;
use ftc_master::Fmu;
use ftc_sim::Trace;
use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A run's outcome as `simulate --json` and the worker print it: the
/// scenario's name, `status` ("ok" or "error"), the summary, the largest
/// `||e||` over the second half and what the FMUs logged of a run that
/// finished, the message of one that did not; `loop_seconds`, the time the
/// FMUs took to instantiate, initialize and step, and `seconds`, the whole
/// run's since `start`.
pub fn run_object(
    scenario: &Scenario,
    outcome: Result<Trace, String>,
    start: Instant,
    loop_seconds: f64,
) -> serde_json::Value {
    let mut object = serde_json::json!({ "scenario": scenario.name });
    match outcome {
        Ok(trace) => {
            object["status"] = "ok".into();
            object["summary"] =
                serde_json::to_value(trace.summary()).expect("a summary serializes");
            object["late_error"] = trace.max_error_after(scenario.config.duration / 2.0).into();
            object["log"] = trace.log.into();
        }
        Err(message) => {
            object["status"] = "error".into();
            object["error"] = message.into();
        }
    }
    object["loop_seconds"] = loop_seconds.into();
    object["seconds"] = start.elapsed().as_secs_f64().into();
    object
}

enum LoadedController {
    Fmi2(Box<Fmu>),
    Fmi3(Box<Fmu3>),
}

impl LoadedController {
    fn load(path: &Path, fmi: FmiVersion) -> Result<Self, String> {
        Ok(match fmi {
            FmiVersion::Two => LoadedController::Fmi2(Box::new(Fmu::load(path)?)),
            FmiVersion::Three => LoadedController::Fmi3(Box::new(Fmu3::load(path)?)),
        })
    }

    fn as_controller(&self) -> ControllerFmu<'_> {
        match self {
            LoadedController::Fmi2(fmu) => fmu.as_ref().into(),
            LoadedController::Fmi3(fmu) => fmu.as_ref().into(),
        }
    }
}

/// The FMUs a worker's runs share.
pub struct Worker {
    controllers: Controllers,
    folder: tempfile::TempDir,
    arm: Option<Fmu>,
}

/// The controller FMU given, or those packaged for the runs, by what their
/// archive is made of.
struct Controllers {
    fmi: FmiVersion,
    given: Option<LoadedController>,
    packaged: HashMap<String, LoadedController>,
}

impl Worker {
    /// A worker whose runs go through the controller FMU at `given`, or
    /// through one packaged for each run's arm, in version `fmi`.
    pub fn new(given: Option<&Path>, fmi: FmiVersion) -> Result<Worker, String> {
        let given = given
            .map(|path| LoadedController::load(path, fmi))
            .transpose()?;
        let folder = tempfile::Builder::new()
            .prefix("worker-")
            .tempdir()
            .map_err(|e| format!("cannot make the worker's folder: {e}"))?;
        Ok(Worker {
            controllers: Controllers {
                fmi,
                given,
                packaged: HashMap::new(),
            },
            folder,
            arm: None,
        })
    }

    /// Reads scenarios from `input` until it ends, writing one line of JSON
    /// to `output` for each, flushed. A line that is not a scenario is
    /// answered with an error object naming what is wrong; the worker goes on.
    pub fn serve(&mut self, input: impl BufRead, mut output: impl Write) -> Result<(), String> {
        for (index, line) in input.lines().enumerate() {
            let line = line.map_err(|e| format!("reading standard input: {e}"))?;
            if line.trim().is_empty() {
                continue;
            }
            let object = self.run_line(&line, index + 1);
            writeln!(output, "{object}")
                .and_then(|_| output.flush())
                .map_err(|e| format!("writing standard output: {e}"))?;
        }
        Ok(())
    }

    fn run_line(&mut self, line: &str, number: usize) -> serde_json::Value {
        let start = Instant::now();
        let name = PathBuf::from(format!("line {number}.json"));
        let scenario = match Scenario::parse(line, "json", &name) {
            Ok(scenario) => scenario,
            Err(error) => {
                return serde_json::json!({
                    "status": "error",
                    "error": error.to_string(),
                    "seconds": start.elapsed().as_secs_f64(),
                })
            }
        };
        let (outcome, loop_seconds) = match self.run(&scenario) {
            Ok(timed) => timed,
            Err(error) => (Err(error), 0.0),
        };
        run_object(&scenario, outcome, start, loop_seconds)
    }

    /// The scenario's law through the shared FMUs, and the loop's seconds.
    fn run(&mut self, scenario: &Scenario) -> Result<(Result<Trace, String>, f64), String> {
        if scenario.master != Master::InProcess {
            ftc_packaging::write_plant_folder(
                &plant_package(scenario),
                Path::new("."),
                self.folder.path(),
            )?;
            // The new description is read while the old one still holds the
            // library, which is therefore not loaded again.
            self.arm = Some(Fmu::open(self.folder.path())?);
        }
        let controller = self.controllers.of(scenario, self.folder.path())?;
        Ok(compare::timed_law_run(
            controller.as_controller(),
            self.arm.as_ref(),
            scenario,
            &scenario.parameters,
            &mut |_| {},
        ))
    }
}

impl Controllers {
    /// The controller of `scenario`'s runs, packaged into `folder` the first
    /// time its kind is asked for.
    fn of(&mut self, scenario: &Scenario, folder: &Path) -> Result<&LoadedController, String> {
        if let Some(given) = &self.given {
            return Ok(given);
        }
        let key = format!(
            "{} joints, nominal model {}",
            scenario.dof(),
            serde_json::to_string(&packaged_chain(scenario)).expect("a chain serializes")
        );
        if !self.packaged.contains_key(&key) {
            let path = folder.join(format!("controller-{}.fmu", self.packaged.len()));
            ftc_packaging::write_file(&path, &controller_fmu_for(scenario, self.fmi)?)?;
            let loaded = LoadedController::load(&path, self.fmi)?;
            self.packaged.insert(key.clone(), loaded);
        }
        Ok(&self.packaged[&key])
    }
}
