//! `worker`, as a campaign drives it: scenarios in on standard input, one a
//! line, each answered with the figures `simulate --json` gives for it, to
//! the bit, by one process that loads its FMUs once.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

const TOOL: &str = env!("CARGO_BIN_EXE_finite-time-controller");

/// The campaign's base scenario as JSON, with the true arm and the start
/// changed as a campaign's run changes them.
fn campaign_run(master: &str, mass_scales: [f64; 2], payload: f64, error: [f64; 2]) -> String {
    let text = std::fs::read_to_string("examples/campaign/two_link_base.toml").unwrap();
    let mut scenario: serde_json::Value =
        serde_json::to_value(toml::from_str::<toml::Value>(&text).unwrap()).unwrap();
    scenario["arm"]["mass_scales"] = mass_scales.to_vec().into();
    scenario["arm"]["payload"] = payload.into();
    scenario["initial"] = serde_json::json!({ "error": error });
    scenario["cosimulation"] = serde_json::json!({ "master": master });
    scenario["duration"] = 4.0.into();
    scenario.to_string()
}

fn figures(object: &serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "status": object["status"],
        "error": object["error"],
        "summary": object["summary"],
        "late_error": object["late_error"],
    })
}

/// What `worker` with `arguments` answers to `runs`, a line each.
fn answers(arguments: &[&std::ffi::OsStr], runs: &[String]) -> Vec<serde_json::Value> {
    let mut worker = Command::new(TOOL)
        .arg("worker")
        .args(arguments)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = worker.stdin.take().unwrap();
    for run in runs {
        writeln!(input, "{run}").unwrap();
    }
    drop(input);
    let output = worker.wait_with_output().unwrap();
    assert!(output.status.success(), "{output:?}");
    String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|line| serde_json::from_str(line).unwrap())
        .collect()
}

fn simulate_json(
    scenario: &str,
    folder: &Path,
    name: &str,
    fmu: Option<&Path>,
) -> serde_json::Value {
    let path = folder.join(format!("{name}.json"));
    std::fs::write(&path, scenario).unwrap();
    let mut command = Command::new(TOOL);
    command
        .args(["simulate", "--json", "--scenario"])
        .arg(&path);
    if let Some(fmu) = fmu {
        command.arg("--fmu").arg(fmu);
    }
    let output = command.output().unwrap();
    assert!(output.status.success(), "{output:?}");
    serde_json::from_slice(&output.stdout).unwrap()
}

#[test]
fn a_worker_answers_each_line_with_the_figures_of_simulate_json_to_the_bit() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = folder.path().join("controller.fmu");
    let packaged = Command::new(TOOL)
        .args(["package", "--dof", "2", "--out"])
        .arg(&fmu)
        .output()
        .unwrap();
    assert!(packaged.status.success(), "{packaged:?}");
    let runs = [
        campaign_run("jacobi", [1.1, 0.9], 0.3, [0.1, -0.05]),
        campaign_run("gauss-seidel", [0.85, 1.2], 0.0, [-0.2, 0.1]),
        "{\"name\": \"not a scenario\", \"arm\": {\"kind\": \"two-link\", \"links\": 3}}".into(),
        campaign_run("jacobi", [0.8, 0.8], 0.5, [0.0, 0.2]),
        campaign_run("in-process", [1.2, 1.0], 0.1, [0.05, 0.05]),
    ];
    let answers = answers(&["--fmu".as_ref(), fmu.as_os_str()], &runs);
    assert_eq!(answers.len(), runs.len());

    let refused = &answers[2];
    assert_eq!(refused["status"], "error");
    let message = refused["error"].as_str().unwrap();
    assert!(
        message.contains("line 3") && message.contains("arm"),
        "{message}"
    );

    for (k, (run, answer)) in runs.iter().zip(&answers).enumerate() {
        if k == 2 {
            continue;
        }
        assert_eq!(answer["status"], "ok", "run {k}: {answer}");
        assert!(
            answer["late_error"].as_f64().unwrap() < 1e-3,
            "run {k}: {answer}"
        );
        let loop_seconds = answer["loop_seconds"].as_f64().unwrap();
        assert!(loop_seconds > 0.0 && loop_seconds <= answer["seconds"].as_f64().unwrap());
        let alone = simulate_json(run, folder.path(), &format!("run{k}"), Some(&fmu));
        assert_eq!(figures(answer), figures(&alone), "run {k}");
    }
    // The runs differ: each answer is its own run's.
    assert_ne!(answers[0]["late_error"], answers[3]["late_error"]);
}

#[test]
fn a_worker_without_a_controller_fmu_packages_one_per_kind_of_arm() {
    let folder = tempfile::tempdir().unwrap();
    let three_link = std::fs::read_to_string("examples/scenarios/three_link.toml").unwrap();
    let mut scenario: serde_json::Value =
        serde_json::to_value(toml::from_str::<toml::Value>(&three_link).unwrap()).unwrap();
    scenario["duration"] = 1.0.into();
    let runs = [
        campaign_run("jacobi", [1.0, 1.0], 0.0, [0.1, 0.1]),
        scenario.to_string(),
    ];
    for (k, (run, answer)) in runs.iter().zip(&answers(&[], &runs)).enumerate() {
        assert_eq!(answer["status"], "ok", "run {k}: {answer}");
        let alone = simulate_json(run, folder.path(), &format!("run{k}"), None);
        assert_eq!(figures(answer), figures(&alone), "run {k}");
    }
}
