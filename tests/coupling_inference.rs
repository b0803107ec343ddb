//! The coupling inferred: the same FMU, every choice at its default, under
//! the Rust master in Jacobi and Gauss-Seidel order, with the arm's `qddot`
//! connected and not connected. Each figure is held at what docs/performance.md
//! quotes (within 1.5x either way), and the measured-`qddot` rows against the
//! best setting told by hand for the same row.

use std::path::Path;
use std::process::Command;

const TWO_LINK: &str = r#"
name = "2-DOF"
duration = 6.0
hold = "zero-order"
[arm]
kind = "two-link"
[disturbance]
amplitudes = [0.5, 0.5]
growth_rate = 1.0
frequencies = [2.0, 3.0]
phases = [0.0, 1.5707963267948966]
[trajectory]
kind = "sines"
amplitudes = [0.5, 0.4]
frequencies = [1.0, 1.5]
"#;

const SEVEN_LINK: &str = r#"
name = "7-link tapered"
duration = 6.0
hold = "zero-order"
[arm]
kind = "tapered"
joints = 7
base_mass = 3.0
mass_ratio = 0.8
base_length = 0.45
length_ratio = 0.9
rotor_inertia = 1.0
[disturbance]
amplitudes = [0.3, 0.3, 0.2, 0.2, 0.1, 0.1, 0.05]
growth_rate = 1.0
[trajectory]
kind = "sines"
amplitudes = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
frequencies = [0.6, 0.75, 0.9, 1.05, 1.2, 1.35, 1.5]
[bounds]
samples = 2000
margin = 1.2
"#;

/// `max ||e||` on [3, 6] s of `simulate --json` on `scenario` with the
/// `[cosimulation]` and `[controller]` lines given.
fn late_error(folder: &Path, scenario: &str, cosimulation: &str, controller: &str) -> f64 {
    let path = folder.join("scenario.toml");
    let text = format!("{scenario}\n[cosimulation]\n{cosimulation}\n[controller]\n{controller}\n");
    std::fs::write(&path, text).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
        .args(["simulate", "--json", "--scenario"])
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let run: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(run["status"], "ok", "{cosimulation}: {stdout}");
    run["late_error"].as_f64().unwrap()
}

fn assert_at(figure: f64, quoted: f64, row: &str) {
    println!("{row}: {figure:.2e} (quoted {quoted:.2e})");
    assert!(
        figure <= 1.5 * quoted && figure >= quoted / 1.5,
        "{row}: {figure:e}, quoted {quoted:e}"
    );
}

#[test]
fn the_defaults_match_the_setting_each_master_needs() {
    let folder = tempfile::tempdir().unwrap();
    let rows = [
        (
            "2-DOF",
            TWO_LINK,
            r#"master = "jacobi""#,
            1.42e-5,
            "acceleration_timing = \"previous-torque\"\njump_estimate = \"inertia\"",
            1.11e-5,
        ),
        (
            "2-DOF",
            TWO_LINK,
            r#"master = "gauss-seidel""#,
            1.44e-5,
            r#"acceleration_timing = "current""#,
            1.44e-5,
        ),
        (
            "7-link",
            SEVEN_LINK,
            r#"master = "jacobi""#,
            5.53e-5,
            "acceleration_timing = \"previous-torque\"\njump_estimate = \"identified\"",
            5.53e-5,
        ),
        (
            "7-link",
            SEVEN_LINK,
            r#"master = "gauss-seidel""#,
            4.38e-5,
            r#"acceleration_timing = "current""#,
            4.38e-5,
        ),
    ];
    for (arm, scenario, master, quoted, told, best) in rows {
        let defaults = late_error(folder.path(), scenario, master, "");
        assert_at(defaults, quoted, &format!("{arm}, {master}, defaults"));
        let by_hand = late_error(folder.path(), scenario, master, told);
        assert_at(by_hand, best, &format!("{arm}, {master}, {told}"));
        assert!(
            defaults <= 2.0 * by_hand,
            "{arm}, {master}: {defaults:e} against {by_hand:e}"
        );
    }
}

#[test]
fn an_arm_that_reports_no_acceleration_is_followed_from_qdot() {
    let folder = tempfile::tempdir().unwrap();
    for (arm, scenario, master, quoted) in [
        ("2-DOF", TWO_LINK, "jacobi", 9.34e-6),
        ("2-DOF", TWO_LINK, "gauss-seidel", 9.33e-6),
        ("7-link", SEVEN_LINK, "jacobi", 2.95e-2),
        ("7-link", SEVEN_LINK, "gauss-seidel", 2.87e-2),
    ] {
        let cosimulation = format!("master = \"{master}\"\nqddot = \"not-connected\"");
        let late = late_error(folder.path(), scenario, &cosimulation, "");
        assert_at(
            late,
            quoted,
            &format!("{arm}, {master}, qddot not connected"),
        );
    }
}
