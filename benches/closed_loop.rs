//! The 2-DOF reference scenario (docs/law.md), 6 s at 1 kHz, first-order
//! hold, timed side by side in one run: the Rust master driving the FMU with the
//! Rust arm (4 and 10 RK4 sub-steps), and fmpy driving the same FMU with a
//! Python arm (4 sub-steps).
//!
//!     cargo bench --bench closed_loop

use finite_time_controller::fmu_controller::FmuController;
use ftc_law::Parameters;
use ftc_master::Fmu;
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
}
