//! The FMUs in the Reference-FMUs' `fmusim` (the FMI standard's reference
//! master, prebuilt at `../shared/tools/fmusim`, or `$FMUSIM`): the FMI 2.0
//! and FMI 3.0 controllers fed the open-loop signal of tests/data from a CSV
//! file, and the arm and trajectory FMUs of an SSP file, each run to the end
//! with nothing logged, its outputs those of the Rust master stepping the
//! same FMU with the same inputs.

mod common;

use finite_time_controller::cosimulation::write_system;
use finite_time_controller::scenario::Scenario;
use ftc_master::Fmu;
use std::path::{Path, PathBuf};
use std::process::Command;

const STEP: f64 = 1e-3;

fn fmusim() -> PathBuf {
    let path = std::env::var_os("FMUSIM")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/tools/fmusim/fmusim")
        });
    assert!(
        path.is_file(),
        "no fmusim at {} (set FMUSIM to its path)",
        path.display()
    );
    path
}

/// fmusim's result: the header and, per row, each column's text (an array's
/// elements separated by spaces).
struct Recorded {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Recorded {
    fn column(&self, name: &str) -> Vec<&str> {
        let index = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|row| row[index].as_str()).collect()
    }

    /// The numbers of `name` at every row after the first (after each step).
    fn after_each_step(&self, name: &str) -> Vec<Vec<f64>> {
        self.column(name)[1..]
            .iter()
            .map(|text| text.split(' ').map(|x| x.parse().unwrap()).collect())
            .collect()
    }

    /// After each step, the scalar variables `names`, one row per step.
    fn scalars_after_each_step(&self, names: &[&str]) -> Vec<Vec<f64>> {
        let columns: Vec<Vec<Vec<f64>>> = names
            .iter()
            .map(|name| self.after_each_step(name))
            .collect();
        (0..self.rows.len() - 1)
            .map(|k| columns.iter().map(|column| column[k][0]).collect())
            .collect()
    }
}

/// Runs `fmu` in fmusim for `stop` seconds at the step, its inputs from
/// `inputs` if given; fails on any warning or error logged.
fn run(fmu: &Path, inputs: Option<&Path>, stop: f64) -> Recorded {
    let folder = tempfile::tempdir().unwrap();
    let out = folder.path().join("out.csv");
    let mut command = Command::new(fmusim());
    command.args(["--interface-type", "cs", "--log-level", "warning"]);
    command.args(["--stop-time", &stop.to_string()]);
    command.args(["--output-interval", &STEP.to_string()]);
    if let Some(inputs) = inputs {
        command.arg("--input-file").arg(inputs);
    }
    let output = command
        .arg("--output-file")
        .arg(&out)
        .arg(fmu)
        .output()
        .unwrap();
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        output.status.success(),
        "fmusim on {}: {log}",
        fmu.display()
    );
    assert!(
        log.trim().is_empty(),
        "fmusim logged on {}: {log}",
        fmu.display()
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    let rows = lines
        .map(|line| line.split(',').map(str::to_string).collect())
        .collect();
    Recorded { header, rows }
}

/// The open-loop signal as fmusim's input file, its arrays as FMI 2.0 scalars
/// (`q[1]`) or as FMI 3.0 arrays (`q`, elements separated by spaces).
fn signal_file(folder: &Path, arrays: bool) -> (PathBuf, Vec<String>, Vec<Vec<f64>>) {
    let (mut names, rows) = common::read_csv(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/open_loop_2dof.csv"),
    );
    names.remove(0);
    let base = |name: &str| name.split('[').next().unwrap().to_string();
    let mut columns: Vec<String> = Vec::new();
    for name in &names {
        let column = if arrays { base(name) } else { name.clone() };
        if !columns.contains(&column) {
            columns.push(column);
        }
    }
    let mut out = format!("time,{}\n", columns.join(","));
    for row in &rows {
        let cells: Vec<String> = columns
            .iter()
            .map(|column| {
                let elements: Vec<String> = names
                    .iter()
                    .zip(&row[1..])
                    .filter(|(name, _)| *name == column || (arrays && base(name) == *column))
                    .map(|(_, x)| format!("{x:?}"))
                    .collect();
                elements.join(" ")
            })
            .collect();
        out.push_str(&format!("{:?},{}\n", row[0], cells.join(",")));
    }
    let path = folder.join(if arrays { "signal3.csv" } else { "signal2.csv" });
    std::fs::write(&path, out).unwrap();
    (path, names, rows)
}

/// `|a - b| <= 1e-12 max(1, |b|)` for every element, with the largest gap.
fn assert_close(what: &str, ours: &[Vec<f64>], theirs: &[Vec<f64>]) {
    assert_eq!(ours.len(), theirs.len(), "{what}: rows");
    let mut largest = 0.0f64;
    for (a, b) in ours.iter().zip(theirs) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (x, y) in a.iter().zip(b) {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                "{what}: {x} against {y}"
            );
            largest = largest.max((x - y).abs());
        }
    }
    println!(
        "{what}: {} rows, largest difference {largest:.1e}",
        ours.len()
    );
}

/// Steps `fmu` from `t = 0` with the inputs `names` set to each row of
/// `inputs` before each step, and returns `outputs` after each step.
fn rust_master(
    fmu: &Fmu,
    names: &[String],
    inputs: &[Vec<f64>],
    outputs: &[&str],
    steps: usize,
) -> Vec<Vec<f64>> {
    let slave = common::initialized(fmu);
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let (inputs_vr, outputs_vr) = (
        fmu.value_references(&names).unwrap(),
        fmu.value_references(outputs).unwrap(),
    );
    let mut values = vec![0.0; outputs.len()];
    (0..steps)
        .map(|k| {
            if let Some(row) = inputs.get(k) {
                slave.set_real(&inputs_vr, row).unwrap();
            }
            slave.do_step(k as f64 * STEP, STEP).unwrap();
            slave.get_real(&outputs_vr, &mut values).unwrap();
            values.clone()
        })
        .collect()
}

/// fmusim feeds the controllers the same signal: the FMI 3.0 FMU's torques
/// (arrays, and scalars) are the FMI 2.0 FMU's as fmusim writes them,
/// character for character, and the Rust master's on the FMI 2.0 FMU to 1e-12.
#[test]
fn fmusim_runs_both_controllers_on_the_open_loop_signal() {
    let folder = tempfile::tempdir().unwrap();
    let fmi2 = folder.path().join("FiniteTimeController.fmu");
    ftc_packaging::write_fmu(2, &fmi2).unwrap();
    let fmi3 = folder.path().join("FiniteTimeController3.fmu");
    std::fs::write(&fmi3, ftc_packaging::controller_fmu3().unwrap()).unwrap();
    let (inputs2, names, rows) = signal_file(folder.path(), false);
    let (inputs3, _, _) = signal_file(folder.path(), true);
    let stop = rows.last().unwrap()[0];
    let two = run(&fmi2, Some(&inputs2), stop);
    let three = run(&fmi3, Some(&inputs3), stop);
    let torques2: Vec<String> = two
        .column("v[1]")
        .iter()
        .zip(two.column("v[2]"))
        .map(|(a, b)| format!("{a} {b}"))
        .collect();
    assert_eq!(three.column("v"), torques2);
    assert_eq!(three.column("time"), two.column("time"));
    // The FMI 3.0 FMU of scalars reads the FMI 2.0 FMU's signal file.
    let scalars = folder.path().join("FiniteTimeController3_scalars_2dof.fmu");
    std::fs::write(&scalars, ftc_packaging::controller_fmu3_scalars(2).unwrap()).unwrap();
    let of_scalars = run(&scalars, Some(&inputs2), stop);
    for name in ["time", "v[1]", "v[2]"] {
        assert_eq!(of_scalars.column(name), two.column(name), "{name}");
    }

    let fmu = Fmu::load(&fmi2).unwrap();
    let signal: Vec<Vec<f64>> = rows.iter().map(|row| row[1..].to_vec()).collect();
    let steps = rows.len() - 1;
    let rust = rust_master(&fmu, &names, &signal, &["v[1]", "v[2]"], steps);
    assert_close(
        "fmusim's FMI 3.0 torques against the Rust master's",
        &three.after_each_step("v"),
        &rust,
    );
}

/// The arm FMU under a constant torque, and the trajectory FMU, of the
/// section 7 SSP file: fmusim's `q, q'` and `q_d, ..., q_d'''` are the Rust
/// master's.
#[test]
fn fmusim_runs_the_arm_and_trajectory_fmus() {
    let folder = tempfile::tempdir().unwrap();
    let scenario = Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/two_link_sines.json"),
    )
    .unwrap();
    let system = folder.path().join("system.ssp");
    write_system(&scenario, Path::new("."), &system).unwrap();
    let ssp = ftc_master::ssp::SspFile::open(&system).unwrap();
    let paths = ssp.fmu_paths();
    let (arm, trajectory) = (&paths[1], &paths[2]);
    let stop = 1.0;
    let steps = (stop / STEP).round() as usize;

    let torque = [3.0, -1.0];
    let inputs = folder.path().join("torque.csv");
    std::fs::write(
        &inputs,
        format!(
            "time,v[1],v[2]\n0,{},{}\n{stop},{},{}\n",
            torque[0], torque[1], torque[0], torque[1]
        ),
    )
    .unwrap();
    let recorded = run(arm, Some(&inputs), stop);
    let names = ["q[1]", "q[2]", "qdot[1]", "qdot[2]"];
    let theirs = recorded.scalars_after_each_step(&names);
    let v = vec!["v[1]".to_string(), "v[2]".to_string()];
    let rust = rust_master(
        &Fmu::load(arm).unwrap(),
        &v,
        &vec![torque.to_vec(); steps],
        &names,
        steps,
    );
    assert_close("fmusim's arm FMU against the Rust master's", &theirs, &rust);

    let recorded = run(trajectory, None, stop);
    let names = ["q_d[1]", "q_d[2]", "q_d_dot[1]", "q_d_dddot[2]"];
    let theirs = recorded.scalars_after_each_step(&names);
    let rust = rust_master(&Fmu::load(trajectory).unwrap(), &[], &[], &names, steps);
    assert_close(
        "fmusim's trajectory FMU against the Rust master's",
        &theirs,
        &rust,
    );
}
