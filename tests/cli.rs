//! The command line as a user runs it: a scenario of their own through a
//! 3-joint FMU, a comparison, bound estimation, and the errors they see.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn text(output: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

const THREE_JOINTS: &str = r#"
name = "my 3-joint arm"
duration = 3.0
[arm]
kind = "planar"
links = [
  { mass = 2.0, length = 0.5, rotor_inertia = 0.4 },
  { mass = 1.5, length = 0.4, rotor_inertia = 0.3 },
  { mass = 0.8, length = 0.3, rotor_inertia = 0.2 },
]
[disturbance]
amplitudes = [0.2, 0.1, 0.05]
growth_rate = 1.0
[trajectory]
kind = "sines"
amplitudes = [0.4, 0.3, 0.2]
frequencies = [1.0, 1.5, 2.0]
[initial]
q = [0.1, -0.1, 0.1]
[bounds]
samples = 500
"#;

/// The last row of a summary table whose first cell is `label`, split into cells.
fn row(table: &str, label: &str) -> Vec<String> {
    table
        .lines()
        .find(|line| line.starts_with(&format!("| {label} |")))
        .unwrap_or_else(|| panic!("no row {label} in\n{table}"))
        .split('|')
        .map(|cell| cell.trim().to_string())
        .filter(|cell| !cell.is_empty())
        .collect()
}

fn final_error(cells: &[String]) -> f64 {
    cells[6].parse().unwrap()
}

#[test]
fn simulate_and_compare_a_scenario_of_ones_own() {
    let fmu = common::package(3);
    let folder = tempfile::tempdir().unwrap();
    let scenario = folder.path().join("mine.toml");
    std::fs::write(&scenario, THREE_JOINTS).unwrap();
    let out = folder.path().join("results");
    let (fmu_path, scenario_path, out_path) = (
        fmu.path.to_str().unwrap(),
        scenario.to_str().unwrap(),
        out.to_str().unwrap(),
    );

    let output = run(&[
        "simulate",
        "--scenario",
        scenario_path,
        "--fmu",
        fmu_path,
        "--out",
        out_path,
    ]);
    let (stdout, stderr) = text(&output);
    assert!(output.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("my 3-joint arm: 3 joints"), "{stdout}");
    let law = row(&stdout, "this law (FMU, as configured)");
    assert!(final_error(&law) < 1e-4, "{stdout}");
    let results = out.join("mine");
    for name in [
        "trace.csv",
        "tracking_error.svg",
        "tracking_error.png",
        "torque.png",
        "sliding_variable.svg",
        "tracking_error_per_joint.png",
    ] {
        let size = std::fs::metadata(results.join(name))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(size > 1000, "{name}: {size} bytes");
    }
    let csv = std::fs::read_to_string(results.join("trace.csv")).unwrap();
    assert!(csv.starts_with("t,q[1],q[2],q[3],qdot[1]"));
    assert_eq!(csv.lines().count(), 3002, "a header and 3001 samples");

    let output = run(&[
        "compare",
        "--scenario",
        scenario_path,
        "--fmu",
        fmu_path,
        "--out",
        out_path,
    ]);
    let (stdout, stderr) = text(&output);
    assert!(output.status.success(), "{stdout}\n{stderr}");
    let rows: Vec<Vec<String>> = finite_time_controller::compare::CONTROLLERS
        .iter()
        .map(|label| row(&stdout, label))
        .collect();
    assert!(final_error(&rows[0]) < 1e-4, "{stdout}");
    // The law ends more accurate than PD and the boundary layer, and its torque
    // varies far less than the explicit sign rule's.
    for baseline in &rows[2..] {
        assert!(
            final_error(baseline) > 10.0 * final_error(&rows[0]),
            "{stdout}"
        );
    }
    let variation = |cells: &[String]| cells[9].trim_end_matches(" N m").parse::<f64>().unwrap();
    assert!(variation(&rows[1]) > 5.0 * variation(&rows[0]), "{stdout}");
    assert!(std::fs::read_to_string(results.join("compare.md"))
        .unwrap()
        .contains("PD computed torque"));
    for name in [
        "compare_tracking_error.png",
        "compare_torque.svg",
        "compare_0.csv",
        "compare_3.csv",
    ] {
        assert!(results.join(name).exists(), "{name}");
    }
}

#[test]
fn bounds_prints_a_working_parameter_table() {
    let output = run(&["bounds", "--samples", "500"]);
    let (stdout, stderr) = text(&output);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stdout.contains("the built-in 2-DOF arm, 2 joints"),
        "{stdout}"
    );
    // The sampled eigenvalue bounds of the 2-DOF arm (docs/law.md section 7).
    let sampled = row(&stdout, "lambda_max_invM");
    let lambda_max: f64 = sampled[1].parse().unwrap();
    assert!((lambda_max - 1.757).abs() < 0.01, "{stdout}");
    // The printed [controller] table is a valid scenario section.
    let table = &stdout[stdout.find("[controller]").unwrap()..];
    let scenario = format!(
        "duration = 1.0\n[arm]\nkind = \"two-link\"\n[trajectory]\nkind = \"sines\"\namplitudes = [0.5, 0.4]\nfrequencies = [1.0, 1.5]\n{table}"
    );
    let parsed =
        finite_time_controller::scenario::Scenario::parse(&scenario, "toml", Path::new("b.toml"))
            .unwrap();
    assert!((parsed.parameters.lambda_max_inv_m - 1.2 * lambda_max).abs() < 1e-5);

    let output = run(&[
        "bounds",
        "--arm",
        "tapered",
        "--joints",
        "4",
        "--samples",
        "200",
    ]);
    assert!(output.status.success());
    assert!(text(&output).0.contains("tapered 4-link arm, 4 joints"));
}

#[test]
fn mistakes_exit_with_a_message() {
    let folder = tempfile::tempdir().unwrap();
    let bad = folder.path().join("bad.toml");
    std::fs::write(
        &bad,
        THREE_JOINTS.replace("amplitudes = [0.4, 0.3, 0.2]", "amplitudes = [0.4, 0.3]"),
    )
    .unwrap();
    let out = folder.path().join("results");
    let out = out.to_str().unwrap();
    let output = run(&[
        "simulate",
        "--scenario",
        bad.to_str().unwrap(),
        "--out",
        out,
    ]);
    let (_, stderr) = text(&output);
    assert!(!output.status.success());
    assert!(
        stderr.contains("bad.toml: trajectory.amplitudes: has 2 entries; the arm has 3 joints"),
        "{stderr}"
    );

    let two_joint_fmu = common::package(2);
    let good = folder.path().join("good.toml");
    std::fs::write(&good, THREE_JOINTS).unwrap();
    let output = run(&[
        "simulate",
        "--scenario",
        good.to_str().unwrap(),
        "--fmu",
        two_joint_fmu.path.to_str().unwrap(),
        "--out",
        out,
    ]);
    let (_, stderr) = text(&output);
    assert!(!output.status.success());
    assert!(
        stderr.contains("the FMU has 2 joints, the scenario's arm 3"),
        "{stderr}"
    );

    let output = run(&["bounds", "--margin", "0.5"]);
    assert!(text(&output)
        .1
        .contains("--margin 0.5: expected a number >= 1"));
    let output = run(&["simulate"]);
    assert!(text(&output).1.contains("--scenario"));
    let output = run(&["--help"]);
    let (stdout, _) = text(&output);
    for command in ["package", "simulate", "compare", "bounds"] {
        assert!(stdout.contains(command), "{stdout}");
    }
}

/// `package --system` writes a scenario's SSP file named after its stem, and
/// refuses a scenario whose `M_hat` would come from a signal source.
#[test]
fn package_system_writes_the_scenarios_ssp_file() {
    let folder = tempfile::tempdir().unwrap();
    let scenario = folder.path().join("my arm.toml");
    std::fs::write(&scenario, THREE_JOINTS).unwrap();
    let out = folder.path().join("my arm.ssp");
    let output = run(&[
        "package",
        "--system",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = text(&output);
    assert!(output.status.success(), "{stdout}{stderr}");
    assert!(stdout.contains("3 joints"), "{stdout}");
    let ssp = ftc_master::ssp::SspFile::open(&out).unwrap();
    assert_eq!(ssp.structure.name, "my_arm");
    assert_eq!(ssp.structure.description, "my 3-joint arm");
    assert_eq!(ssp.structure.components.len(), 3);
    assert_eq!(ssp.structure.stop_time, 3.0);

    let nominal = folder.path().join("nominal.toml");
    std::fs::write(
        &nominal,
        format!("{THREE_JOINTS}\n[model]\nmass_scale = 0.9\n[controller]\ninertia_estimate = \"model\"\n"),
    )
    .unwrap();
    let output = run(&["package", "--system", nominal.to_str().unwrap()]);
    let (_, stderr) = text(&output);
    assert!(!output.status.success());
    assert!(
        stderr.contains("nominal.toml: controller.inertia_estimate = \"model\" takes M_hat and F_hat from a signal source"),
        "{stderr}"
    );
}

/// The binary copied out of the build tree, run from an empty folder with no
/// cargo on the PATH and no CARGO_* variables: what `cargo install` gives a user.
#[test]
fn the_installed_binary_packages_and_simulates_outside_the_source_tree() {
    let folder = tempfile::tempdir().unwrap();
    let binary = folder.path().join("finite-time-controller");
    std::fs::copy(env!("CARGO_BIN_EXE_finite-time-controller"), &binary).unwrap();
    std::fs::write(folder.path().join("mine.toml"), THREE_JOINTS).unwrap();
    let run_there = |args: &[&str]| {
        let mut command = Command::new(&binary);
        command.args(args).current_dir(folder.path()).env_clear();
        if let Some(home) = std::env::var_os("HOME") {
            command.env("HOME", home);
        }
        command.env("PATH", "/usr/bin:/bin").output().unwrap()
    };

    let packaged = run_there(&["package", "--dof", "3", "--out", "arm3.fmu"]);
    assert!(packaged.status.success(), "{:?}", text(&packaged));
    let archive = std::fs::File::open(folder.path().join("arm3.fmu")).unwrap();
    let mut archive = zip::ZipArchive::new(archive).unwrap();
    let shared_library = archive
        .by_name("binaries/linux64/FiniteTimeController.so")
        .unwrap();
    // About 1.4 MB: the law, and the URDF reader and rigid-body dynamics of a
    // packaged nominal model.
    assert!(
        shared_library.size() <= 2 << 20,
        "the FMU's binary is {} bytes; at most 2 MiB stripped",
        shared_library.size()
    );
    drop(shared_library);

    let simulated = run_there(&[
        "simulate",
        "--scenario",
        "mine.toml",
        "--fmu",
        "arm3.fmu",
        "--out",
        "results",
    ]);
    let (stdout, stderr) = text(&simulated);
    assert!(simulated.status.success(), "{stdout}\n{stderr}");
    assert!(
        final_error(&row(&stdout, "this law (FMU, as configured)")) < 1e-3,
        "{stdout}"
    );
    assert!(folder.path().join("results/mine/trace.csv").exists());
}

/// `simulate --json`: one JSON object per run, for scripts and campaign
/// workers; a run that fails is an object with the FMU's message, and the
/// command still succeeds.
#[test]
fn simulate_json_reports_a_run_as_one_object() {
    let out = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/two_link_sines.json");
    let output = run(&[
        "simulate",
        "--scenario",
        scenario.to_str().unwrap(),
        "--json",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    let (stdout, stderr) = text(&output);
    assert!(output.status.success(), "{stderr}");
    let object: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(object["status"], "ok", "{stdout}");
    let late = object["late_error"].as_f64().unwrap();
    assert!(late > 0.0 && late <= 2e-5, "{stdout}");
    assert!(object["summary"]["max_torque_step"].as_f64().unwrap() <= 0.5);
    assert!(
        std::fs::read_dir(out.path()).unwrap().next().is_none(),
        "--json writes nothing under --out"
    );

    let folder = tempfile::tempdir().unwrap();
    let diverging = folder.path().join("diverging.toml");
    std::fs::write(
        &diverging,
        "duration = 2.0\nhold = \"zero-order\"\n[arm]\nkind = \"two-link\"\n\
         [disturbance]\namplitudes = [1e7, 1e7]\n\
         [trajectory]\nkind = \"sines\"\namplitudes = [0.5, 0.4]\nfrequencies = [1.0, 1.5]\n",
    )
    .unwrap();
    let output = run(&[
        "simulate",
        "--scenario",
        diverging.to_str().unwrap(),
        "--json",
    ]);
    let (stdout, stderr) = text(&output);
    assert!(output.status.success(), "{stderr}");
    let object: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(object["status"], "error", "{stdout}");
    assert!(
        object["error"]
            .as_str()
            .unwrap()
            .contains("the arm's state is not finite after the step"),
        "{stdout}"
    );
}

#[test]
fn package_and_simulate_with_fmi_3() {
    let out = tempfile::tempdir().unwrap();
    let fmu = out.path().join("FiniteTimeController3.fmu");
    let output = run(&["package", "--fmi", "3", "--out", fmu.to_str().unwrap()]);
    let (stdout, stderr) = text(&output);
    assert!(output.status.success(), "{stderr}");
    assert!(stdout.contains("FMI 3.0; n = 2 joints"), "{stdout}");
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let mut description = String::new();
    std::io::Read::read_to_string(
        &mut archive.by_name("modelDescription.xml").unwrap(),
        &mut description,
    )
    .unwrap();
    assert!(description.contains(r#"fmiVersion="3.0""#));
    assert!(archive
        .by_name(&format!(
            "binaries/{}/FiniteTimeController3.{}",
            ftc_fmi3::PLATFORM,
            std::env::consts::DLL_EXTENSION
        ))
        .is_ok());

    // The same run through either version, the FMU given or packaged.
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/two_link_sines.json");
    let runs: Vec<serde_json::Value> = [
        vec!["--fmi", "2"],
        vec!["--fmi", "3"],
        vec!["--fmi", "3", "--fmu", fmu.to_str().unwrap()],
    ]
    .iter()
    .map(|extra| {
        let mut args = vec![
            "simulate",
            "--scenario",
            scenario.to_str().unwrap(),
            "--json",
        ];
        args.extend(extra);
        let output = run(&args);
        let (stdout, stderr) = text(&output);
        assert!(output.status.success(), "{stderr}");
        let mut object: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(object["status"], "ok", "{stdout}");
        for timing in ["seconds", "loop_seconds"] {
            object.as_object_mut().unwrap().remove(timing);
        }
        // The log names the FMI call that logged: the same messages otherwise.
        let log = object["log"].as_array().unwrap().iter();
        let log: Vec<String> = log
            .map(|line| line.as_str().unwrap().replace("fmi3DoStep", "fmi2DoStep"))
            .collect();
        assert!(!log.is_empty(), "{stdout}");
        object["log"] = log.into();
        object
    })
    .collect();
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[1], runs[2]);

    let output = run(&["package", "--fmi", "3", "--dof", "3"]);
    let (_, stderr) = text(&output);
    assert!(!output.status.success());
    assert!(
        stderr.contains("--dof") && stderr.contains("--fmi"),
        "{stderr}"
    );
}
