//! The dynamics of real arms from their URDF against the field's reference
//! library: Pinocchio (tests/python/pinocchio_reference.py) on the Franka Panda
//! with its fingers locked, the UR5 and the Kinova Jaco 2, over random states.

mod common;

use ftc_dynamics::{crba, forward_dynamics, inverse_dynamics_rate, rnea, Data, JointMotion, Model};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const RELATIVE: f64 = 1e-9;

#[derive(Deserialize)]
struct Reference {
    urdf: PathBuf,
    joints: Vec<String>,
    locked: BTreeMap<String, f64>,
    gravity: Vec<f64>,
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    qdot: Vec<f64>,
    qddot: Vec<f64>,
    tau_in: Vec<f64>,
    mass_matrix: Vec<f64>,
    tau: Vec<f64>,
    rate: Vec<f64>,
    forward: Vec<f64>,
}

fn reference(robot: &str) -> Reference {
    let folder = tempfile::tempdir().unwrap();
    let out = folder.path().join(format!("{robot}.json"));
    let (ok, _, stderr) =
        common::python("pinocchio_reference.py", &[robot.as_ref(), out.as_os_str()]);
    assert!(
        ok,
        "Pinocchio's reference failed (pip install -r tests/python/requirements.txt):\n{stderr}"
    );
    serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
}

/// `|ours - theirs| <= RELATIVE * max(1, max |theirs|)`, element by element.
fn assert_agrees(what: &str, robot: &str, ours: &[f64], theirs: &[f64]) {
    let scale = theirs.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= RELATIVE * scale,
            "{robot}: {what}[{k}] = {a:e}, Pinocchio {b:e} (scale {scale:e})"
        );
    }
    assert_eq!(ours.len(), theirs.len(), "{robot}: {what} sizes");
}

fn agrees_with_pinocchio(robot: &str) {
    let reference = reference(robot);
    let model =
        Model::from_urdf_file(&reference.urdf, &reference.joints, &reference.locked).unwrap();
    assert_eq!(model.gravity.as_slice(), reference.gravity.as_slice());
    let n = model.joints.len();
    let mut data = Data::new(&model);
    let (mut tau, mut rate, mut qddot) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for s in &reference.samples {
        crba(&model, &mut data, &s.q);
        assert_agrees("M", robot, data.mass_matrix(), &s.mass_matrix);
        let motion = JointMotion {
            q: &s.q,
            qdot: &s.qdot,
            qddot: &s.qddot,
        };
        rnea(&model, &mut data, motion, &mut tau);
        assert_agrees("inverse dynamics", robot, &tau, &s.tau);
        inverse_dynamics_rate(&model, &mut data, motion, &mut tau, &mut rate);
        assert_agrees("inverse dynamics (with the rate)", robot, &tau, &s.tau);
        assert_agrees("F", robot, &rate, &s.rate);
        assert!(forward_dynamics(
            &model, &mut data, &s.q, &s.qdot, &s.tau_in, &mut qddot
        ));
        assert_agrees("forward dynamics", robot, &qddot, &s.forward);
    }
}

#[test]
fn franka_panda_with_its_fingers_locked() {
    agrees_with_pinocchio("panda");
}

#[test]
fn universal_robots_ur5() {
    agrees_with_pinocchio("ur5");
}

#[test]
fn kinova_jaco_2_with_continuous_joints() {
    agrees_with_pinocchio("kinova");
}

/// `bounds --urdf ... --json`, as a script reads it: the sampled eigenvalue
/// bounds bracket those of Pinocchio's `M^-1` at its own random states.
#[test]
fn the_tool_samples_the_bounds_of_a_urdf_arm() {
    let reference = reference("ur5");
    let bounds = |extra: &[&str]| {
        let output = Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
            .args(["bounds", "--urdf"])
            .arg(&reference.urdf)
            .args(extra)
            .output()
            .unwrap();
        (
            output.status.success(),
            String::from_utf8_lossy(&output.stdout).into_owned(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    let joints = reference.joints.join(",");
    let (ok, stdout, stderr) = bounds(&["--joints", &joints, "--json", "--samples", "500"]);
    assert!(ok, "{stderr}");
    let values: BTreeMap<String, f64> = serde_json::from_str(&stdout).unwrap();
    let keys: Vec<&str> = values.keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        [
            "alpha1_0",
            "alpha1_1",
            "c3",
            "c4",
            "c5",
            "lambda_max_invM",
            "lambda_min_invM"
        ]
    );
    let n = reference.joints.len();
    for s in &reference.samples {
        let m = nalgebra::DMatrix::from_row_slice(n, n, &s.mass_matrix);
        let eigenvalues = m.symmetric_eigenvalues();
        let (smallest, largest) = (1.0 / eigenvalues.max(), 1.0 / eigenvalues.min());
        assert!(
            values["lambda_min_invM"] <= smallest,
            "{smallest} below {values:?}"
        );
        assert!(
            largest <= values["lambda_max_invM"],
            "{largest} above {values:?}"
        );
    }
    for c in ["c3", "c4", "c5"] {
        assert!(values[c] > 0.0, "{c} = {}", values[c]);
    }

    // A nominal model: uniform mass errors give rho_model = |s - 1| (times the
    // margin); mixed-sign ones within 20 % keep the eigenvalues of M^-1 M_hat
    // within [0.8, 1.2], but its 2-norm distance to I goes well beyond 0.2.
    let nominal_rho = |scales: &str| {
        let (ok, stdout, stderr) = bounds(&[
            "--joints",
            &joints,
            "--json",
            "--samples",
            "200",
            "--mass-scale",
            scales,
        ]);
        assert!(ok, "{stderr}");
        let values: BTreeMap<String, f64> = serde_json::from_str(&stdout).unwrap();
        values["rho_model"]
    };
    assert!((nominal_rho("1.1") - 0.12).abs() < 1e-9);
    assert!(nominal_rho("1.2,0.8,1.15,0.85,1.2,0.8") > 2.0 * 0.2 * 1.2);

    let mut reversed = reference.joints.clone();
    reversed.reverse();
    for (args, reason) in [
        (
            vec!["--joints".to_string(), "wrist_9_joint".into()],
            "joint \"wrist_9_joint\" is not in the URDF",
        ),
        (
            vec!["--joints".to_string(), reversed.join(",")],
            "list the joints from the base out",
        ),
        (vec![], "--urdf needs --joints"),
        (
            vec![
                "--joints".to_string(),
                joints.clone(),
                "--lock".into(),
                "elbow_joint=x".into(),
            ],
            "--lock elbow_joint=x: expected NAME=VALUE",
        ),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, _, stderr) = bounds(&args);
        assert!(!ok && stderr.contains(reason), "{args:?}: {stderr}");
    }
}

/// A Panda scenario file: `[arm] kind = "urdf"`, a nominal model 10 % heavy
/// supplying `M_hat` and `F_hat`, the bounds sampled before the run.
fn panda_scenario(urdf: &Path, inertia_estimate: &str) -> String {
    let model = if inertia_estimate == "model" {
        "[model]\nmass_scale = 1.1\n"
    } else {
        ""
    };
    format!(
        r#"
name = "Franka Panda"
duration = 4.0
hold = "first-order"
[arm]
kind = "urdf"
file = "{}"
joints = ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6", "panda_joint7"]
locked = {{ panda_finger_joint1 = 0.02, panda_finger_joint2 = 0.02 }}
[disturbance]
amplitudes = [0.5, 0.5, 0.3, 0.3, 0.1, 0.1, 0.05]
growth_rate = 1.0
[trajectory]
kind = "sines"
offsets = [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8]
amplitudes = [0.3, 0.2, 0.3, 0.2, 0.3, 0.2, 0.3]
frequencies = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1]
[initial]
q = [0.05, -0.45, 0.05, -1.95, 0.05, 1.55, 0.85]
[bounds]
samples = 300
{model}[controller]
inertia_estimate = "{inertia_estimate}"
rho_model = 0.2
"#,
        urdf.display()
    )
}

fn final_and_step(stdout: &str) -> (f64, f64) {
    let cells: Vec<&str> = stdout
        .lines()
        .find(|line| line.starts_with("| this law (FMU, implicit) |"))
        .unwrap_or_else(|| panic!("no summary in\n{stdout}"))
        .split('|')
        .map(str::trim)
        .filter(|cell| !cell.is_empty())
        .collect();
    let step = cells[8].trim_end_matches(" N m").parse().unwrap();
    (cells[6].parse().unwrap(), step)
}

/// The Panda through its 7-joint FMU: with the scalar estimate (`rho` 0.9987)
/// the loop is lost; with a nominal model whose masses are 10 % off it tracks.
#[test]
fn a_urdf_arm_tracks_through_the_fmu_with_a_nominal_model() {
    let reference = reference("panda");
    let folder = tempfile::tempdir().unwrap();
    let run = |inertia_estimate: &str| {
        let scenario = folder.path().join(format!("panda_{inertia_estimate}.toml"));
        std::fs::write(&scenario, panda_scenario(&reference.urdf, inertia_estimate)).unwrap();
        let output = Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
            .args(["simulate", "--scenario"])
            .arg(&scenario)
            .arg("--out")
            .arg(folder.path())
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
        assert!(
            output.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
        final_and_step(&stdout)
    };
    let (with_model, step) = run("model");
    assert!(with_model <= 1e-3, "final ||e|| {with_model:e}");
    assert!(step <= 0.5, "largest torque step {step} N m");
    let (scalar, _) = run("scalar");
    assert!(
        scalar > 0.1,
        "the scalar estimate should lose this arm: {scalar:e}"
    );
}
