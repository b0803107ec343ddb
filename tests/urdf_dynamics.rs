//! The dynamics of real arms from their URDF against the field's reference
//! library: Pinocchio (tests/python/pinocchio_reference.py) on the Franka Panda
//! with its fingers locked, the UR5 and the Kinova Jaco 2, over random states.

mod common;

use finite_time_controller::compare::through_fmu;
use finite_time_controller::cosimulation::{
    plant_package, through_pair, through_ssp, write_system,
};
use finite_time_controller::scenario::Scenario;
use ftc_dynamics::{crba, forward_dynamics, inverse_dynamics_rate, rnea, Data, JointMotion, Model};
use ftc_law::{AccelerationTiming, InertiaEstimate, NominalSource, Parameters};
use ftc_master::{Coupling, Fmu};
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
                "--mass-scale".into(),
                "1.5,0.6,1.45,0.65,1.5,0.6".into(),
            ],
            "the law needs rho_model < 1",
        ),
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

/// A scenario for a URDF arm of example-robot-data: sines about a bent
/// posture, a disturbance growing like `1 + t`, the torque starting at the
/// nominal model's gravity, a nominal model whose masses are `mass_scale`
/// times the arm's, the bounds sampled before the run.
fn urdf_scenario(robot: &str, hold: &str, controller: &str) -> Scenario {
    let reference = reference(robot);
    let locked: Vec<String> = reference
        .locked
        .iter()
        .map(|(name, value)| format!("{name} = {value}"))
        .collect();
    let joints: Vec<String> = reference.joints.iter().map(|j| format!("{j:?}")).collect();
    let (posture, amplitudes, mass_scale): (&[f64], &[f64], f64) = match robot {
        "panda" => (
            &[0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8],
            &[0.5, 0.5, 0.3, 0.3, 0.1, 0.1, 0.05],
            1.1,
        ),
        _ => (
            &[0.0, -1.2, 1.5, -1.9, -1.57, 0.0],
            &[1.0, 1.0, 0.5, 0.2, 0.2, 0.1],
            0.85,
        ),
    };
    let n = posture.len();
    let list = |xs: Vec<f64>| format!("{xs:?}");
    let text = format!(
        r#"
name = "{robot}"
duration = 6.0
hold = "{hold}"
[arm]
kind = "urdf"
file = "{urdf}"
joints = [{joints}]
locked = {{ {locked} }}
[disturbance]
amplitudes = {amplitudes:?}
growth_rate = 1.0
[trajectory]
kind = "sines"
offsets = {posture:?}
amplitudes = {sine_amplitudes}
frequencies = {frequencies}
[initial]
q = {q0}
v = "gravity"
[bounds]
samples = 300
[model]
mass_scale = {mass_scale}
[controller]
{inertia}rho_model = 0.2
{controller}
[cosimulation]
master = "{master}"
"#,
        master = if hold == "first-order" {
            "in-process"
        } else {
            "jacobi"
        },
        inertia = if controller.contains("inertia_estimate") {
            ""
        } else {
            "inertia_estimate = \"model\"\n"
        },
        urdf = reference.urdf.display(),
        joints = joints.join(", "),
        locked = locked.join(", "),
        sine_amplitudes = list((0..n).map(|i| [0.3, 0.2][i % 2]).collect()),
        frequencies = list((0..n).map(|i| 0.5 + 0.1 * i as f64).collect()),
        q0 = list(posture.iter().map(|x| x + 0.05).collect()),
    );
    Scenario::parse(&text, "toml", Path::new(&format!("{robot}.toml"))).unwrap()
}

/// The Panda and the UR5 with nominal models 10 % and 15 % off: through the
/// pair of FMUs under a Jacobi master (measured `qddot`, the arm holding each
/// torque), and with the current `qddot` and a first-order hold in the tool's
/// loop, both through the 7-joint (6-joint) controller FMU.
#[test]
fn urdf_arms_track_through_the_fmus_with_a_nominal_model() {
    // The figures docs/manual.md quotes: ||e|| on [3, 6] s and the largest
    // torque step through the pair, ||e|| with a first-order hold.
    for (robot, quoted_late, quoted_step, quoted_ramped) in [
        ("panda", 3.47e-6, 0.10, 1.82e-7),
        ("ur5", 3.83e-6, 0.34, 8.79e-8),
    ] {
        let folder = tempfile::tempdir().unwrap();
        let scenario = urdf_scenario(robot, "zero-order", "");
        let packaged = common::package(scenario.dof());
        let controller = Fmu::load(&packaged.path).unwrap();
        let arm_path = folder.path().join("ArmPlant.fmu");
        ftc_packaging::write_plant_fmu(&plant_package(&scenario), Path::new("."), &arm_path)
            .unwrap();
        let arm = Fmu::load(&arm_path).unwrap();
        let pair = |scenario: &Scenario| {
            let parameters = Parameters {
                acceleration_timing: AccelerationTiming::PreviousTorque,
                ..scenario.parameters.clone()
            };
            through_pair(
                &controller,
                &arm,
                scenario,
                &parameters,
                Coupling::Jacobi,
                &mut |_| {},
            )
            .unwrap()
        };
        let jacobi = pair(&scenario);
        let (late, step) = (
            jacobi.max_error_after(3.0),
            jacobi.summary().max_torque_step,
        );
        common::assert_within(
            late,
            quoted_late,
            1.5,
            &format!("{robot}, Jacobi: max ||e|| on [3, 6] s"),
        );
        common::assert_within(
            step,
            quoted_step,
            1.5,
            &format!("{robot}, Jacobi: largest torque step"),
        );
        // The implicit rule alone, the torque not held at its mean, leaves
        // h times the unmodelled dynamics in s: twenty times the error.
        let plain = pair(&urdf_scenario(
            robot,
            "zero-order",
            "discretization = \"implicit\"\ntorque_output = \"reached\"",
        ));
        assert!(
            plain.max_error_after(3.0) > 20.0 * late,
            "{robot}: {:e} against {late:e}",
            plain.max_error_after(3.0)
        );

        let ramped = urdf_scenario(robot, "first-order", "");
        let parameters = Parameters {
            acceleration_timing: AccelerationTiming::Current,
            ..ramped.parameters.clone()
        };
        let trace = through_fmu(&controller, &ramped, &parameters, &mut |_| {}).unwrap();
        let ramped_late = trace.max_error_after(3.0);
        eprintln!(
            "{robot}: Jacobi {late:.2e} (plain {:.2e}), largest torque step {step:.3} N m; first-order hold {ramped_late:.2e}",
            plain.max_error_after(3.0)
        );
        common::assert_within(
            ramped_late,
            quoted_ramped,
            1.5,
            &format!("{robot}, first-order hold: max ||e|| on [3, 6] s"),
        );
    }
}

/// With the scalar estimate (`rho` 0.9987 on the Panda) the loop is lost.
#[test]
fn the_scalar_estimate_loses_the_panda() {
    let mut scenario = urdf_scenario("panda", "zero-order", "");
    scenario.parameters.inertia_estimate = InertiaEstimate::Scalar;
    scenario.config.duration = 2.0;
    let packaged = common::package(scenario.dof());
    let controller = Fmu::load(&packaged.path).unwrap();
    let parameters = scenario.parameters.clone();
    let lost = match through_fmu(&controller, &scenario, &parameters, &mut |_| {}) {
        Ok(trace) => trace.summary().final_error > 0.1,
        Err(message) => message.contains("diverged"),
    };
    assert!(lost, "the scalar estimate should lose this arm");
}

/// The controller FMU with the Panda's nominal model packaged in it
/// (`package --urdf`): `inertia_estimate` starts at 2, and the pair under
/// the Jacobi master gives the torques of the same model handed as inputs
/// (whose rate the tool's pair runner takes by central differences).
#[test]
fn the_nominal_model_packaged_in_the_fmu_replaces_the_inputs() {
    let scenario = urdf_scenario("panda", "zero-order", "");
    let chain = scenario
        .nominal_chain
        .clone()
        .expect("a URDF arm with a [model]");
    let folder = tempfile::tempdir().unwrap();
    let packaged_path = folder.path().join("FiniteTimeController.fmu");
    ftc_packaging::write_fmu_with_model(&chain, Path::new(""), &packaged_path).unwrap();
    let packaged = Fmu::load(&packaged_path).unwrap();
    let plain = common::package(scenario.dof());
    let plain = Fmu::load(&plain.path).unwrap();
    let arm_path = folder.path().join("ArmPlant.fmu");
    ftc_packaging::write_plant_fmu(&plant_package(&scenario), Path::new("."), &arm_path).unwrap();
    let arm = Fmu::load(&arm_path).unwrap();

    assert_eq!(common::integer_start(&packaged, "inertia_estimate"), 2);

    let run = |controller: &Fmu, nominal: NominalSource| {
        let mut parameters = Parameters {
            acceleration_timing: AccelerationTiming::PreviousTorque,
            ..scenario.parameters.clone()
        };
        parameters.estimation.nominal = nominal;
        through_pair(
            controller,
            &arm,
            &scenario,
            &parameters,
            Coupling::Jacobi,
            &mut |_| {},
        )
        .unwrap()
    };
    let inside = run(&packaged, NominalSource::Packaged);
    let inputs = run(&plain, NominalSource::Inputs);
    let difference = common::torque_difference(&inside, &inputs);
    eprintln!(
        "packaged: {:.2e}, inputs: {:.2e}, torques apart by {difference:.1e} N m",
        inside.max_error_after(3.0),
        inputs.max_error_after(3.0)
    );
    assert!(difference <= 1e-8, "torques apart by {difference:e} N m");
    assert!(inside.max_error_after(3.0) <= 1e-3);
}

/// `inertia_estimate = 2` without a packaged model, and a packaged URDF the
/// FMU cannot read, are refused with their reasons.
#[test]
fn a_nominal_model_the_fmu_does_not_have_or_cannot_read_is_refused() {
    let plain = common::package(7);
    let plain = Fmu::load(&plain.path).unwrap();
    let slave = plain.instantiate("no model", false).unwrap();
    slave.enter_initialization_mode().unwrap();
    common::assert_refused(vec![(
        slave.set_integer(&[plain.value_reference("inertia_estimate").unwrap()], &[2]),
        "inertia_estimate = 2: this FMU has no nominal model packaged in it",
    )]);

    let scenario = urdf_scenario("panda", "zero-order", "");
    let chain = scenario.nominal_chain.clone().unwrap();
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("FiniteTimeController.fmu");
    ftc_packaging::write_fmu_with_model(&chain, Path::new(""), &path).unwrap();
    let packaged = Fmu::load(&path).unwrap();
    let resources = PathBuf::from(packaged.resource_uri().trim_start_matches("file://"));
    std::fs::write(resources.join("panda.urdf"), "<robot name=\"broken\"><link").unwrap();
    let error = packaged
        .instantiate("broken", false)
        .err()
        .expect("a URDF that does not parse is refused at instantiation");
    let messages = error.messages.join("\n");
    assert!(
        messages.contains("the packaged nominal model") && messages.contains("panda.urdf"),
        "{messages}"
    );

    let mut wrong = chain.clone();
    wrong.joints[3] = "panda_joint44".into();
    let refused = ftc_packaging::write_fmu_with_model(&wrong, Path::new(""), &path)
        .expect_err("a joint that is not in the URDF");
    assert!(
        refused.contains("panda.urdf") && refused.contains("\"panda_joint44\" is not in the URDF"),
        "{refused}"
    );
}

/// examples/urdf: fmpy couples the controller FMU, the nominal model packaged
/// in it, to the arm simulated by Pinocchio from the same URDF, in Jacobi
/// and in Gauss-Seidel order, the arm holding the torque, the controller at
/// its defaults. The figures examples/urdf/README.md quotes.
#[test]
fn fmpy_couples_the_packaged_fmu_to_a_pinocchio_arm() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/urdf/fmpy_pinocchio.py");
    for (robot, order, quoted_late, quoted_step) in [
        ("panda", "jacobi", 3.0e-6, 0.132),
        ("panda", "gauss-seidel", 2.77e-6, 0.132),
        ("ur5", "jacobi", 9.05e-7, 0.161),
        ("ur5", "gauss-seidel", 8.0e-7, 0.161),
    ] {
        let output = Command::new("python3")
            .arg(&script)
            .arg(robot)
            .args(["--order", order, "--tool"])
            .arg(env!("CARGO_BIN_EXE_finite-time-controller"))
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            output.status.success(),
            "{robot}, {order}: {stdout}\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let what = format!("{robot}, fmpy, {order} order");
        common::assert_within(
            common::printed_figure(&stdout, "max ||e|| on [3, 6] s:"),
            quoted_late,
            1.5,
            &format!("{what}: max ||e|| on [3, 6] s"),
        );
        common::assert_within(
            common::printed_figure(&stdout, "largest torque step:"),
            quoted_step,
            1.5,
            &format!("{what}: largest torque step"),
        );
    }
}

/// URDF files the dynamics cannot use are refused with the file, the
/// element and the reason.
#[test]
fn urdf_files_that_cannot_give_an_arm_are_refused() {
    let folder = tempfile::tempdir().unwrap();
    let link = |name: &str, inertial: &str| format!("<link name=\"{name}\">{inertial}</link>");
    let good = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;
    let joint = |name: &str, parent: &str, child: &str| {
        format!(
            "<joint name=\"{name}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{child}\"/>\
             <axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        )
    };
    let robot = |body: String| format!("<robot name=\"test\">{body}</robot>");
    let cases = [
        ("broken", "<robot name=\"broken\"><link".to_string(), "j1,j2", "broken.urdf"),
        (
            "branching",
            robot(link("base", "") + &link("a", good) + &link("b", good) + &joint("j1", "base", "a") + &joint("j2", "base", "b")),
            "j1,j2",
            "joint \"j2\" hangs from the base, not from \"j1\": the controlled joints must form one serial chain",
        ),
        (
            "indefinite",
            robot(link("base", "") + &link("a", r#"<inertial><mass value="1"/><inertia ixx="-0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#) + &joint("j1", "base", "a")),
            "j1",
            "link \"a\": <inertia ixx=\"-0.1\"",
        ),
        (
            "massless",
            robot(link("base", "") + &link("a", "") + &joint("j1", "base", "a")),
            "j1",
            "joint \"j1\" moves no mass",
        ),
    ];
    for (name, text, joints, reason) in cases {
        let path = folder.path().join(format!("{name}.urdf"));
        std::fs::write(&path, text).unwrap();
        let output = Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
            .args(["bounds", "--urdf"])
            .arg(&path)
            .args(["--joints", joints])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            !output.status.success()
                && stderr.contains(&format!("{name}.urdf"))
                && stderr.contains(reason),
            "{name}: {stderr}"
        );
    }
}

/// The Panda's whole loop as one SSP file (`package --system` of a scenario
/// with `inertia_estimate = "packaged"`): the controller FMU carries the
/// nominal model, the arm FMU the URDF, the trajectory FMU the sines. The
/// Rust master and fmpy's SSP runner run it as it is.
#[test]
fn the_panda_loop_as_an_ssp_file() {
    let scenario = urdf_scenario("panda", "zero-order", "inertia_estimate = \"packaged\"");
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("panda.ssp");
    write_system(&scenario, Path::new("."), &path).unwrap();
    let rust = through_ssp(&path, Coupling::Jacobi, 1e-3).unwrap();
    let (late, step) = (rust.max_error_after(3.0), rust.summary().max_torque_step);
    let (ok, stdout, stderr) = common::python("fmpy_ssp.py", &[path.as_os_str()]);
    eprintln!("Rust master: {late:.2e}, largest torque step {step:.3} N m\n{stdout}");
    assert!(ok, "{stdout}\n{stderr}");
    // The figures docs/manual.md quotes for the file.
    common::assert_within(late, 3.47e-6, 1.5, "Rust master: max ||e|| on [3, 6] s");
    common::assert_within(step, 0.10, 1.5, "Rust master: largest torque step");
    let fmpy_late = common::printed_figure(&stdout, "largest ||e|| on [3, 6] s:");
    common::assert_within(fmpy_late, 3.47e-6, 1.5, "fmpy: max ||e|| on [3, 6] s");
}

/// A payload on a URDF arm: the arm FMU's chain carries it, and its last
/// body is that much heavier; the nominal model does not know it.
#[test]
fn a_urdf_arm_can_carry_a_payload() {
    let reference = reference("ur5");
    let joints: Vec<String> = reference.joints.iter().map(|j| format!("{j:?}")).collect();
    let text = format!(
        "duration = 1.0\n[arm]\nkind = \"urdf\"\nfile = \"{}\"\njoints = [{}]\npayload = 2.0\npayload_at = [0.0, 0.0, 0.05]\n\
         [trajectory]\nkind = \"sines\"\namplitudes = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\nfrequencies = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\n\
         [model]\nmass_scale = 1.0\n",
        reference.urdf.display(),
        joints.join(", ")
    );
    let scenario = Scenario::parse(&text, "toml", Path::new("ur5.toml")).unwrap();
    let ftc_sim::arm::ArmDefinition::Urdf { chain, .. } = &scenario.arm_definition else {
        panic!("a URDF definition");
    };
    let payload = chain
        .payload
        .expect("the arm FMU's chain carries the payload");
    assert_eq!((payload.mass, payload.at), (2.0, [0.0, 0.0, 0.05]));
    let carried = chain.load(Path::new("")).unwrap();
    let bare = Model::from_urdf_file(&reference.urdf, &reference.joints, &BTreeMap::new()).unwrap();
    let mass = |m: &Model| m.joints.last().unwrap().inertia.mass;
    assert!((mass(&carried) - mass(&bare) - 2.0).abs() < 1e-12);
    assert_eq!(scenario.nominal_chain.unwrap().payload, None);
}
