//! The 2-DOF reference scenario (docs/law.md), 6 s at 1 kHz, first-order
//! hold, timed side by side in one run: the Rust master driving the FMU with the
//! Rust arm (4 and 10 RK4 sub-steps), and fmpy driving the same FMU with a
//! Python arm (4 sub-steps); and the section 7 scenario file (zero-order
//! hold, 10 sub-steps) as the pair of FMUs under the Jacobi master against the
//! FMU in the tool's own loop.
//!
//!     cargo bench --bench closed_loop

use finite_time_controller::cosimulation::{plant_package, through_pair};
use finite_time_controller::fmu_controller::FmuController;
use finite_time_controller::scenario::Scenario;
use ftc_law::{AccelerationTiming, Parameters};
use ftc_master::{Coupling, Fmu};
use ftc_sim::plant::PlanarArm;
use ftc_sim::reference::Sinusoids;
use ftc_sim::{simulate, Hold, SimConfig};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

const REPEATS: usize = 5;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(|a, b| a.total_cmp(b));
    xs[xs.len() / 2]
}

fn rust_master(fmu: &Fmu, substeps: usize) -> f64 {
    median(
        (0..REPEATS)
            .map(|_| {
                let slave = fmu.instantiate("bench", false).unwrap();
                let mut controller =
                    FmuController::new(fmu, &slave, &Parameters::default(), &[0.0, 0.0]).unwrap();
                let config = SimConfig {
                    substeps,
                    ..SimConfig::section7(Hold::FirstOrder)
                };
                let start = Instant::now();
                let trace = simulate(
                    &mut controller,
                    &PlanarArm::section7(),
                    &Sinusoids::section7(),
                    &config,
                )
                .unwrap();
                let seconds = start.elapsed().as_secs_f64();
                assert!(trace.summary().final_error < 1e-6);
                seconds
            })
            .collect(),
    )
}

/// The scenario through the pair of FMUs, or through the controller FMU with
/// the arm in-process; seconds, median of [`REPEATS`].
fn scenario_run(controller: &Fmu, arm: Option<&Fmu>, scenario: &Scenario) -> f64 {
    let parameters = Parameters {
        acceleration_timing: AccelerationTiming::PreviousTorque,
        ..scenario.parameters.clone()
    };
    let config = SimConfig {
        acceleration_timing: AccelerationTiming::PreviousTorque,
        ..scenario.config.clone()
    };
    median(
        (0..REPEATS)
            .map(|_| {
                let start = Instant::now();
                let trace = match arm {
                    Some(arm) => through_pair(
                        controller,
                        arm,
                        scenario,
                        &parameters,
                        Coupling::Jacobi,
                        &mut |_| {},
                    )
                    .unwrap(),
                    None => {
                        let slave = controller.instantiate("bench", false).unwrap();
                        let mut law =
                            FmuController::new(controller, &slave, &parameters, &config.v0)
                                .unwrap();
                        simulate(
                            &mut law,
                            scenario.arm.plant(),
                            &scenario.trajectory,
                            &config,
                        )
                        .unwrap()
                    }
                };
                let seconds = start.elapsed().as_secs_f64();
                assert!(trace.max_error_after(3.0) < 1e-4);
                seconds
            })
            .collect(),
    )
}

fn python(arguments: &[&str], parse: impl Fn(&str) -> Option<f64>) -> Option<f64> {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let runs: Option<Vec<f64>> = (0..REPEATS)
        .map(|_| {
            let start = Instant::now();
            let output = Command::new(&python).args(arguments).output().ok()?;
            let wall = start.elapsed().as_secs_f64();
            output
                .status
                .success()
                .then(|| parse(&String::from_utf8_lossy(&output.stdout)).unwrap_or(wall))
        })
        .collect();
    runs.map(median)
}

fn main() {
    let folder = tempfile::tempdir().unwrap();
    let fmu_path = folder.path().join("FiniteTimeController.fmu");
    ftc_packaging::write_fmu(2, &fmu_path).unwrap();
    let fmu = Fmu::load(&fmu_path).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let fmpy_script = root.join("tests/python/fmpy_cosim.py");

    let rust_4 = rust_master(&fmu, 4);
    let rust_10 = rust_master(&fmu, 10);
    let fmpy = python(
        &[
            fmpy_script.to_str().unwrap(),
            fmu_path.to_str().unwrap(),
            "--benchmark",
        ],
        |out| out.split_whitespace().nth(1)?.parse().ok(),
    );
    println!("closed loop, 2-DOF arm, 6 s at h = 1 ms, first-order hold; median of {REPEATS}");
    println!("| run | seconds | Rust master is faster by |");
    println!("|---|---|---|");
    println!("| Rust master + Rust arm, 4 RK4 sub-steps | {rust_4:.4} | |");
    match fmpy {
        Some(s) => println!(
            "| fmpy + Python arm, 4 RK4 sub-steps (loop only) | {s:.4} | {:.0}x |",
            s / rust_4
        ),
        None => println!("| fmpy + Python arm | not run: python3 with fmpy not found | |"),
    }
    println!("| Rust master + Rust arm, 10 RK4 sub-steps | {rust_10:.4} | |");

    let scenario = Scenario::load(&root.join("examples/scenarios/two_link_sines.json")).unwrap();
    let arm_path = folder.path().join("ArmPlant.fmu");
    ftc_packaging::write_plant_fmu(&plant_package(&scenario), Path::new("."), &arm_path).unwrap();
    let arm = Fmu::load(&arm_path).unwrap();
    let in_process = scenario_run(&fmu, None, &scenario);
    let pair = scenario_run(&fmu, Some(&arm), &scenario);
    println!();
    println!("section 7 scenario file, zero-order hold, 10 RK4 sub-steps; median of {REPEATS}");
    println!("| run | seconds | per step | against the tool's loop |");
    println!("|---|---|---|---|");
    println!(
        "| controller FMU, arm in the tool's loop | {in_process:.4} | {:.2} us | 1 |",
        in_process / 6e-3
    );
    println!(
        "| pair of FMUs, Jacobi master | {pair:.4} | {:.2} us | {:.2}x |",
        pair / 6e-3,
        pair / in_process
    );
}
