//! The main job: package the 2-joint FMU, load it through the master,
//! co-simulate the arm of docs/law.md section 7, compare with the PD
//! baseline, and write the time series and plots.

use crate::fmu_controller::FmuController;
use crate::report::{self, Quantity};
use ftc_fmu::description::MODEL_NAME;
use ftc_law::{Discretization, Parameters};
use ftc_master::Fmu;
use ftc_sim::baselines::PdComputedTorque;
use ftc_sim::plant::PlanarArm;
use ftc_sim::reference::Sinusoids;
use ftc_sim::{simulate, Hold, SimConfig, Trace};
use std::path::Path;

/// One co-simulation of the section-7 scenario through an instance of `fmu`.
pub fn cosimulate_section7(
    fmu: &Fmu,
    parameters: &Parameters,
    hold: Hold,
) -> Result<Trace, String> {
    let slave = fmu
        .instantiate("controller", false)
        .map_err(|e| e.to_string())?;
    let mut controller = FmuController::new(fmu, &slave, parameters, &[0.0, 0.0])?;
    simulate(
        &mut controller,
        &PlanarArm::section7(),
        &Sinusoids::section7(),
        &SimConfig::section7(hold),
    )
    .map_err(|e| e.to_string())
}

/// The main job's four runs of the section-7 scenario, labelled as its
/// table names them: the implicit rule through `fmu` with a first-order and
/// a zero-order hold, the explicit sign rule, the PD baseline.
pub fn section7_runs(fmu: &Fmu) -> Result<[(&'static str, Trace); 4], String> {
    let implicit = Parameters::default();
    let explicit = Parameters {
        discretization: Discretization::Explicit,
        ..Parameters::default()
    };
    let mut pd = PdComputedTorque::new(2, implicit.mu(), 10.0);
    let pd_trace = simulate(
        &mut pd,
        &PlanarArm::section7(),
        &Sinusoids::section7(),
        &SimConfig::section7(Hold::ZeroOrder),
    )
    .map_err(|e| e.to_string())?;
    Ok([
        (
            "FMU, implicit, first-order hold",
            cosimulate_section7(fmu, &implicit, Hold::FirstOrder)?,
        ),
        (
            "FMU, implicit, zero-order hold",
            cosimulate_section7(fmu, &implicit, Hold::ZeroOrder)?,
        ),
        (
            "FMU, explicit sign, zero-order hold",
            cosimulate_section7(fmu, &explicit, Hold::ZeroOrder)?,
        ),
        ("PD computed torque (same bounds)", pd_trace),
    ])
}

/// The main job's table of `runs`.
pub fn section7_table(runs: &[(&str, Trace)]) -> String {
    let rows: Vec<(&str, _)> = runs
        .iter()
        .map(|(label, trace)| (*label, Ok(trace.summary())))
        .collect();
    report::summary_table(&rows)
}

/// Runs the main job, writes under `out_dir`, and returns the text to print.
pub fn run(out_dir: &Path) -> Result<String, String> {
    let fmu_path = out_dir.join(format!("{MODEL_NAME}.fmu"));
    ftc_packaging::write_fmu(2, &fmu_path)?;
    let fmu = Fmu::load(&fmu_path)?;
    let owned = section7_runs(&fmu)?;
    let runs: Vec<(&str, &Trace)> = owned.iter().map(|(label, trace)| (*label, trace)).collect();
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let files = [
        "section7_first_order_hold.csv",
        "section7_zero_order_hold.csv",
        "section7_explicit_sign.csv",
        "section7_pd.csv",
    ];
    for (name, (_, trace)) in files.iter().zip(&runs) {
        report::write_csv(&out_dir.join(name), trace)?;
    }
    let plots = [
        ("tracking_error", Quantity::ErrorNorm, &runs[..]),
        ("tracking_error_per_joint", Quantity::JointError, &runs[..]),
        ("torque", Quantity::Torque, &runs[..2]),
        ("torque_explicit_sign", Quantity::Torque, &runs[2..3]),
        ("sliding_variable", Quantity::SlidingVariable, &runs[..3]),
    ];
    let plotted = plots
        .iter()
        .map(|(stem, quantity, runs)| report::plot(&out_dir.join(stem), *quantity, runs))
        .collect::<Result<Vec<_>, String>>();
    let plot_line = match plotted {
        Ok(_) => {
            let stems: Vec<&str> = plots.iter().map(|(stem, _, _)| *stem).collect();
            format!("plots (.svg and .png): {}", stems.join(", "))
        }
        Err(reason) => format!("plots not written: {reason}"),
    };

    Ok(format!(
        "FMU: {}\n2-DOF vertical arm of docs/law.md section 7, h = 1 ms, 6 s, disturbance 0.5 (1 + t) (sin 2t, cos 3t)\n\n{}\nwrote to {}: time series (.csv); {plot_line}\n",
        fmu_path.display(),
        section7_table(&owned),
        out_dir.display()
    ))
}
