//! A scenario run through the FMU (as the pair of FMUs, or in the tool's own
//! loop), and the same scenario with this law and every baseline controller
//! side by side.

use crate::cosimulation::{logged, through_pair, ControllerFmu, CONTROLLER};
use crate::fmu_controller::FmuController;
use crate::scenario::Scenario;
use ftc_law::{Discretization, Parameters};
use ftc_master::fmi3::Fmu3;
use ftc_master::Fmu;
use ftc_sim::baselines::{BoundaryLayerSlidingMode, PdComputedTorque};
use ftc_sim::bounds;
use ftc_sim::{simulate_observed, Trace, TrackingController};
use std::time::Instant;

/// Called with the simulated time after every step.
pub type Progress<'a> = &'a mut dyn FnMut(f64);

/// One controller's run of a scenario: its trace, or why it stopped (a
/// baseline may let the arm diverge).
#[derive(Debug, Clone)]
pub struct Run {
    pub label: String,
    pub outcome: Result<Trace, String>,
}

fn closed_loop(
    controller: &mut dyn TrackingController,
    scenario: &Scenario,
    progress: Progress,
) -> Result<Trace, String> {
    simulate_observed(
        controller,
        scenario.arm.plant(),
        scenario.nominal.as_ref().map(|model| model.plant()),
        &scenario.trajectory,
        &scenario.config,
        progress,
    )
    .map_err(|e| e.to_string())
}

/// The scenario's law as its `[cosimulation]` master runs it: the pair of
/// `fmu` and `arm`, or `fmu` in the tool's own loop.
// Kept out of line: callgrind counts a run's loop by this name
// (tests/loop_instructions.rs).
#[inline(never)]
pub fn law_run<'a>(
    fmu: impl Into<ControllerFmu<'a>>,
    arm: Option<&Fmu>,
    scenario: &Scenario,
    parameters: &Parameters,
    progress: Progress,
) -> Result<Trace, String> {
    let fmu = fmu.into();
    let Some(coupling) = scenario.master.coupling() else {
        return match fmu {
            ControllerFmu::Fmi2(fmu) => through_fmu(fmu, scenario, parameters, progress),
            ControllerFmu::Fmi3(fmu) => through_fmu3(fmu, scenario, parameters, progress),
        };
    };
    let arm = arm.ok_or("a pair of FMUs needs the arm FMU")?;
    through_pair(fmu, arm, scenario, parameters, coupling, progress)
}

/// [`law_run`], and the seconds it took.
pub fn timed_law_run<'a>(
    fmu: impl Into<ControllerFmu<'a>>,
    arm: Option<&Fmu>,
    scenario: &Scenario,
    parameters: &Parameters,
    progress: Progress,
) -> (Result<Trace, String>, f64) {
    let start = Instant::now();
    let outcome = law_run(fmu, arm, scenario, parameters, progress);
    (outcome, start.elapsed().as_secs_f64())
}

/// The scenario with `parameters`, through an instance of `fmu` in the
/// tool's own loop.
pub fn through_fmu(
    fmu: &Fmu,
    scenario: &Scenario,
    parameters: &Parameters,
    progress: Progress,
) -> Result<Trace, String> {
    if crate::fmu_controller::joints(fmu) != scenario.dof() {
        return Err(format!(
            "the FMU has {} joints, the scenario's arm {}",
            crate::fmu_controller::joints(fmu),
            scenario.dof()
        ));
    }
    let slave = fmu
        .instantiate(&scenario.name, false)
        .map_err(|e| e.to_string())?;
    let mut controller = FmuController::new(fmu, &slave, parameters, &scenario.config.v0)?;
    let mut trace = closed_loop(&mut controller, scenario, progress)?;
    trace.log.extend(logged(CONTROLLER, slave.log()));
    Ok(trace)
}

/// The scenario with `parameters`, through an instance of the FMI 3.0 FMU
/// `fmu` (its `n` set to the scenario's joints) in the tool's own loop.
pub fn through_fmu3(
    fmu: &Fmu3,
    scenario: &Scenario,
    parameters: &Parameters,
    progress: Progress,
) -> Result<Trace, String> {
    let slave = fmu
        .instantiate(&scenario.name, false)
        .map_err(|e| e.to_string())?;
    let mut controller = FmuController::new3(fmu, &slave, parameters, &scenario.config.v0)?;
    let mut trace = closed_loop(&mut controller, scenario, progress)?;
    trace.log.extend(logged(CONTROLLER, slave.log()));
    Ok(trace)
}

/// The labels of [`compare`]'s runs, in order.
pub const CONTROLLERS: [&str; 4] = [
    "this law (FMU, as configured)",
    "this law, explicit sign (FMU)",
    "PD computed torque",
    "boundary-layer sliding mode",
];

/// The scenario with this law (as configured, and with the explicit sign
/// rule), PD computed torque and a boundary-layer sliding mode. The baselines
/// get the same inertia bounds as the law; the sliding mode's force bounds are
/// sampled from the arm (margin 1.2) and its disturbance.
pub fn compare(
    fmu: &Fmu,
    arm: Option<&Fmu>,
    scenario: &Scenario,
    progress: &mut dyn FnMut(usize, f64),
) -> Vec<Run> {
    let parameters = &scenario.parameters;
    let explicit = Parameters {
        discretization: Discretization::Explicit,
        ..parameters.clone()
    };
    let n = scenario.dof();
    let settings = &scenario.baselines;
    let mut pd = PdComputedTorque::new(n, parameters.mu(), settings.pd_bandwidth);
    let (c1, c2) = bounds::force_bounds(scenario.arm.plant(), 2000, 7);
    let mut smc = BoundaryLayerSlidingMode::new(
        n,
        parameters.lambda_min_inv_m,
        parameters.lambda_max_inv_m,
        settings.smc_lambda,
        settings.smc_boundary_layer,
        1.2 * c1,
        1.2 * c2,
        scenario
            .arm
            .plant()
            .disturbance_law()
            .magnitude_bound(scenario.config.duration),
    );
    let traces = [
        law_run(fmu, arm, scenario, parameters, &mut |t| progress(0, t)),
        law_run(fmu, arm, scenario, &explicit, &mut |t| progress(1, t)),
        closed_loop(&mut pd, scenario, &mut |t| progress(2, t)),
        closed_loop(&mut smc, scenario, &mut |t| progress(3, t)),
    ];
    CONTROLLERS
        .iter()
        .zip(traces)
        .map(|(label, outcome)| Run {
            label: label.to_string(),
            outcome,
        })
        .collect()
}

/// The summary table of `runs`, one row each.
pub fn table(runs: &[Run]) -> String {
    let rows: Vec<(&str, Result<_, String>)> = runs
        .iter()
        .map(|run| {
            (
                run.label.as_str(),
                run.outcome
                    .as_ref()
                    .map(Trace::summary)
                    .map_err(Clone::clone),
            )
        })
        .collect();
    crate::report::summary_table(&rows)
}
