//! The coupling inferred: the same FMU, every choice at its default, under
//! the Rust master in Jacobi, Gauss-Seidel and dependency (OMSimulator's)
//! order, with the arm's `qddot`
//! connected and not connected. Each figure is held at what docs/manual.md
//! quotes (within 1.5x either way), and the measured-`qddot` rows against the
//! best setting told by hand for the same row.

mod common;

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

/// The 7-joint arm of the docs' figure tables.
const SEVEN_LINK: &str = include_str!("../figures/scenarios/seven_link.toml");

/// `max ||e||` on [3, 6] s of `simulate --json` on `scenario` with the
/// `[cosimulation]` and `[controller]` lines given (added to the scenario's
/// own `[controller]` table where it ends in one).
fn late_error(folder: &Path, scenario: &str, cosimulation: &str, controller: &str) -> f64 {
    simulated_json(folder, scenario, cosimulation, controller)["late_error"]
        .as_f64()
        .unwrap()
}

/// What `simulate --json` prints for the run [`late_error`] makes.
fn simulated_json(
    folder: &Path,
    scenario: &str,
    cosimulation: &str,
    controller: &str,
) -> serde_json::Value {
    let path = folder.join("scenario.toml");
    let table = if scenario.contains("\n[controller]\n") {
        ""
    } else {
        "[controller]\n"
    };
    let text = format!("{scenario}\n{table}{controller}\n[cosimulation]\n{cosimulation}\n");
    std::fs::write(&path, text).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_finite-time-controller"))
        .args(["simulate", "--json", "--scenario"])
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let run: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(run["status"], "ok", "{cosimulation}: {stdout}");
    run
}

fn assert_at(figure: f64, quoted: f64, row: &str) {
    common::assert_within(figure, quoted, 1.5, row);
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
            "2-DOF",
            TWO_LINK,
            r#"master = "dependency-order""#,
            1.42e-5,
            r#"acceleration_timing = "current""#,
            1.42e-5,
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
        (
            "7-link",
            SEVEN_LINK,
            r#"master = "dependency-order""#,
            5.50e-5,
            r#"acceleration_timing = "current""#,
            5.50e-5,
        ),
    ];
    for (arm, scenario, master, quoted, told, best) in rows {
        holds_the_row(folder.path(), arm, scenario, master, (quoted, told, best));
    }
}

/// `max ||e||` with the defaults at `quoted`, with the setting `told` at
/// `best`, and the defaults within 2x of the setting.
fn holds_the_row(
    folder: &Path,
    arm: &str,
    scenario: &str,
    master: &str,
    (quoted, told, best): (f64, &str, f64),
) {
    let defaults = late_error(folder, scenario, master, "");
    assert_at(defaults, quoted, &format!("{arm}, {master}, defaults"));
    let by_hand = late_error(folder, scenario, master, told);
    assert_at(by_hand, best, &format!("{arm}, {master}, {told}"));
    assert!(
        defaults <= 2.0 * by_hand,
        "{arm}, {master}: {defaults:e} against {by_hand:e}"
    );
}

/// The Panda and the UR5 with their nominal models packaged: with the
/// defaults the FMU takes the predictive rule and the mean torque each
/// master's hold calls for.
#[test]
fn urdf_arms_with_a_nominal_model_take_the_rules_each_master_needs() {
    let folder = tempfile::tempdir().unwrap();
    let rules = |timing: &str, output: &str| {
        format!("acceleration_timing = \"{timing}\"\ndiscretization = \"predictive\"\ntorque_output = \"{output}\"")
    };
    for (robot, figures, without_qddot) in [
        ("panda", [3.48e-6, 4.13e-6, 5.22e-6], 4.55e-4),
        ("ur5", [3.83e-6, 3.20e-6, 2.39e-6], 3.55e-4),
    ] {
        let scenario = common::urdf_arm(robot);
        let told = [
            ("jacobi", rules("previous-torque", "held-mean")),
            ("gauss-seidel", rules("current", "step-mean")),
            ("dependency-order", rules("current", "held-mean")),
        ];
        for ((master, told), quoted) in told.iter().zip(figures) {
            holds_the_row(
                folder.path(),
                robot,
                &scenario,
                &format!("master = \"{master}\""),
                (quoted, told, quoted),
            );
        }
        for master in ["jacobi", "gauss-seidel"] {
            let cosimulation = format!("master = \"{master}\"\nqddot = \"not-connected\"");
            let late = late_error(folder.path(), &scenario, &cosimulation, "");
            assert_at(
                late,
                without_qddot,
                &format!("{robot}, {master}, qddot not connected"),
            );
        }
    }
}

/// The xArm 7, whose wrist's inertia (1.4e-4 kg m^2) is 3100 times below
/// its base's, under the Panda's disturbances, its nominal model 10 % off:
/// with the defaults `e''(t0)` fades out of `s` (the wrist's within a few
/// steps, docs/law.md section 4) and the model's misses of the arm's jumps
/// are learnt (section 9); without them the wrist swings 12.7 rad and is at
/// 0.1 on [3, 6] s.
#[test]
fn a_light_wrist_is_held_with_the_defaults() {
    let folder = tempfile::tempdir().unwrap();
    let scenario = common::urdf_arm("xarm7");
    let run = simulated_json(folder.path(), &scenario, "master = \"jacobi\"", "");
    let late = run["late_error"].as_f64().unwrap();
    assert_at(late, 3.90e-4, "xArm 7, Jacobi, defaults");
    // 0.132 at the start; with the wrist's e''(t0) faded over the heavy
    // joints' 50 ms the peak was 0.81.
    let peak = run["summary"]["peak_error"].as_f64().unwrap();
    assert_at(peak, 1.47e-1, "xArm 7, Jacobi, defaults: peak");
    let step = run["summary"]["max_torque_step"].as_f64().unwrap();
    assert_at(step, 0.083, "xArm 7, Jacobi, defaults: largest torque step");
}

/// The same wrist where the torque reached is handed out (the torque output
/// without `qddot`, or told with it): half a step of its torque rate off the
/// law's, and lost, as the manual says, with a warning that the error grew.
#[test]
fn a_light_wrist_is_lost_where_the_torque_reached_is_handed_out() {
    let folder = tempfile::tempdir().unwrap();
    let scenario = common::urdf_arm("xarm7");
    for (cosimulation, controller, quoted) in [
        (
            "master = \"jacobi\"\nqddot = \"not-connected\"",
            "",
            5.38e-1,
        ),
        (
            "master = \"jacobi\"",
            "torque_output = \"reached\"",
            3.29e-1,
        ),
        (
            "master = \"jacobi\"\nqddot = \"not-connected\"",
            "torque_output = \"held-mean\"",
            5.42e-1,
        ),
    ] {
        let run = simulated_json(folder.path(), &scenario, cosimulation, controller);
        let row = format!("xArm 7, {cosimulation}, {controller}");
        assert_at(run["late_error"].as_f64().unwrap(), quoted, &row);
        // The manual quotes: a warning 2.1 s after the start that ||e|| is
        // still above 0.1 rad.
        let log = run["log"].as_array().unwrap();
        let warned_at = log.iter().find_map(|line| {
            let line = line.as_str().unwrap();
            let late =
                line.starts_with("controller: Warning") && line.contains("s after the start");
            let at = line.split_once("at t = ")?.1.split_once(':')?.0;
            late.then(|| at.parse::<f64>().unwrap())
        });
        assert!(
            warned_at.is_some_and(|t| (2.0..2.2).contains(&t)),
            "{row}: {log:?}"
        );
    }
}

#[test]
fn an_arm_that_reports_no_acceleration_is_followed_from_qdot() {
    let folder = tempfile::tempdir().unwrap();
    for (arm, scenario, master, quoted) in [
        ("2-DOF", TWO_LINK, "jacobi", 1.05e-5),
        ("2-DOF", TWO_LINK, "gauss-seidel", 1.25e-5),
        ("7-link", SEVEN_LINK, "jacobi", 6.56e-5),
        ("7-link", SEVEN_LINK, "gauss-seidel", 4.99e-5),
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

/// The 7-joint arm started at the torque that holds it, its torque smooth
/// from the start, so that the step means cannot show which torque it holds
/// for a long time: without `qddot` under the Jacobi master the law on the
/// estimate as it is does not ring (the peak error stays near 1e-4).
#[test]
fn an_arm_started_at_the_torque_that_holds_it_is_followed_from_qdot() {
    let folder = tempfile::tempdir().unwrap();
    let held = SEVEN_LINK.replace("[bounds]", "[initial]\nv = \"gravity\"\n[bounds]");
    let run = simulated_json(
        folder.path(),
        &held,
        "master = \"jacobi\"\nqddot = \"not-connected\"",
        "",
    );
    let late = run["late_error"].as_f64().unwrap();
    let peak = run["summary"]["peak_error"].as_f64().unwrap();
    println!("late {late:e}, peak {peak:e}");
    // The manual quotes 6.38e-5 on [3, 6] s and a peak of 9.51e-5.
    assert_at(
        late,
        6.38e-5,
        "7-link started at its gravity torque, qddot not connected",
    );
    assert_at(peak, 9.51e-5, "the same, peak");
}

/// How a hand-written master hands the arm's `qddot` to the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Handing {
    /// Read before the arm gets the new torque (Jacobi order).
    BeforeTheTorque,
    /// Read after the arm got it (OMSimulator's dependency order).
    AfterTheTorque,
    /// Not handed any more: the controller keeps the last value.
    Disconnected,
}

/// What a master that changes its order at 2 s and stops handing `qddot` at
/// 4 s got: how long after each change `acceleration_in_force` followed it
/// (and kept it for a second), the warnings the controller logged, `max
/// ||e||` on [5, 6] s and the largest torque step after the first 10 ms.
struct Followed {
    delays: [Option<f64>; 3],
    warnings: Vec<String>,
    late: f64,
    largest_step: f64,
}

/// `controller` and `arm`, initialized, coupled for 6 s by a hand-written
/// master that reads `qddot` before setting the torque until 2 s, after it
/// until 4 s, and no more from then on, tracking `scenario`'s reference;
/// `estimated` is the `acceleration_in_force` code expected from 4 s on.
fn through_a_changing_master(
    estimated: f64,
    scenario: &finite_time_controller::scenario::Scenario,
    controller: &ftc_master::Slave,
    controller_fmu: &ftc_master::Fmu,
    arm: &ftc_master::Slave,
    arm_fmu: &ftc_master::Fmu,
) -> Followed {
    use ftc_sim::reference::{Reference, ReferenceSample};

    let n = scenario.dof();
    let PairReferences {
        arm_state,
        arm_qddot,
        arm_v,
        inputs,
        torque,
        in_force,
    } = PairReferences::of(controller_fmu, arm_fmu, n);

    let h = 1e-3;
    let (mut state, mut qddot, mut v) = (vec![0.0; 2 * n], vec![0.0; n], vec![0.0; n]);
    let mut r = ReferenceSample::zeros(n);
    let (mut record, mut late) = (Record::default(), 0.0f64);
    for k in 0..6000 {
        let t = k as f64 * h;
        let handing = match t {
            t if t < 2.0 => Handing::BeforeTheTorque,
            t if t < 4.0 => Handing::AfterTheTorque,
            _ => Handing::Disconnected,
        };
        arm.get_real(&arm_state, &mut state).unwrap();
        controller.get_real(&torque, &mut v).unwrap();
        if handing == Handing::BeforeTheTorque {
            arm.get_real(&arm_qddot, &mut qddot).unwrap();
        }
        arm.set_real(&arm_v, &v).unwrap();
        if handing == Handing::AfterTheTorque {
            arm.get_real(&arm_qddot, &mut qddot).unwrap();
        }
        scenario.trajectory.sample_into(t, &mut r);
        let values = controller_inputs(&state, &qddot, &r);
        controller.set_real(&inputs, &values).unwrap();
        controller.do_step(t, h).unwrap();
        arm.do_step(t, h).unwrap();
        record.after_step(t, h, controller, in_force, &v);
        let e = distance(&state[..n], &r.q);
        if t >= 5.0 {
            late = late.max(e);
        }
    }
    let warnings = controller
        .log()
        .into_iter()
        .filter(|record| record.message.contains("the coupling in force changed"))
        .map(|record| record.message)
        .collect();
    Followed {
        delays: [
            record.followed_at(0.0, 1.0),
            record.followed_at(2.0, 2.0),
            record.followed_at(4.0, estimated),
        ],
        warnings,
        late,
        largest_step: record.largest_step,
    }
}

/// What a hand-written master's loop records after each step: the
/// controller's `acceleration_in_force` and the largest torque step after
/// the first 10 ms.
#[derive(Default)]
struct Record {
    codes: Vec<(f64, f64)>,
    largest_step: f64,
    previous_v: Option<Vec<f64>>,
}

impl Record {
    /// After the step from `t`, with `v` the torque handed out over it: the
    /// code read, the torque step taken.
    fn after_step(
        &mut self,
        t: f64,
        h: f64,
        controller: &ftc_master::Slave,
        in_force: u32,
        v: &[f64],
    ) {
        let mut code = [0.0];
        controller.get_real(&[in_force], &mut code).unwrap();
        self.codes.push((t + h, code[0]));
        if let Some(before) = self.previous_v.as_ref().filter(|_| t > 0.01) {
            let step = v.iter().zip(before).map(|(a, b)| (a - b).abs());
            self.largest_step = step.fold(self.largest_step, f64::max);
        }
        self.previous_v = Some(v.to_vec());
    }

    /// The first time after `switch` at which the code read `code` and kept
    /// it for a second, from `switch`.
    fn followed_at(&self, switch: f64, code: f64) -> Option<f64> {
        let codes = &self.codes;
        codes
            .iter()
            .position(|&(t, c)| t > switch && c == code)
            .filter(|&i| {
                codes[i..]
                    .iter()
                    .take_while(|&&(t, _)| t < switch + 1.0)
                    .all(|&(_, c)| c == code)
            })
            .map(|i| codes[i].0 - switch)
    }
}

/// The controller's inputs in the order of [`PairReferences`]' `inputs`:
/// the arm's `q` and `q'` (`state`), `q''`, and the reference's four blocks.
fn controller_inputs(
    state: &[f64],
    qddot: &[f64],
    r: &ftc_sim::reference::ReferenceSample,
) -> Vec<f64> {
    let mut values = state.to_vec();
    values.extend_from_slice(qddot);
    for block in [&r.q, &r.qdot, &r.qddot, &r.qdddot] {
        values.extend_from_slice(block);
    }
    values
}

/// `||a - b||`.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The value references a hand-written master reads and sets on a pair of
/// `n` joints.
struct PairReferences {
    arm_state: Vec<u32>,
    arm_qddot: Vec<u32>,
    arm_v: Vec<u32>,
    inputs: Vec<u32>,
    torque: Vec<u32>,
    in_force: u32,
}

impl PairReferences {
    fn of(controller: &ftc_master::Fmu, arm: &ftc_master::Fmu, n: usize) -> Self {
        let references = |fmu: &ftc_master::Fmu, bases: &[&str]| {
            let names: Vec<String> = bases
                .iter()
                .flat_map(|b| (1..=n).map(move |i| format!("{b}[{i}]")))
                .collect();
            fmu.value_references(&names.iter().map(String::as_str).collect::<Vec<_>>())
                .unwrap()
        };
        let motion: Vec<&str> = ftc_fmu::variables::InputKind::MOTION
            .iter()
            .map(|kind| kind.name())
            .collect();
        PairReferences {
            arm_state: references(arm, &["q", "qdot"]),
            arm_qddot: references(arm, &["qddot"]),
            arm_v: references(arm, &["v"]),
            inputs: references(controller, &motion),
            torque: references(controller, &["v"]),
            in_force: controller.value_reference("acceleration_in_force").unwrap(),
        }
    }
}

/// The controller FMU `write_controller` writes and the arm FMU of
/// `scenario`, written into `folder` and loaded.
fn pair_fmus(
    folder: &Path,
    scenario: &finite_time_controller::scenario::Scenario,
    write_controller: impl FnOnce(&Path),
) -> (ftc_master::Fmu, ftc_master::Fmu) {
    use finite_time_controller::cosimulation::plant_package;
    let (controller_path, arm_path) = (folder.join("c.fmu"), folder.join("a.fmu"));
    write_controller(&controller_path);
    ftc_packaging::write_plant_fmu(&plant_package(scenario), Path::new("."), &arm_path).unwrap();
    (
        ftc_master::Fmu::load(&controller_path).unwrap(),
        ftc_master::Fmu::load(&arm_path).unwrap(),
    )
}

/// What the warnings of a changing master say: the order changed, `qddot`
/// gone; with the scalar estimate, also the estimate corrected once the step
/// means show the torque handed out held.
const CHANGES: [&str; 3] = [
    "under the torque acting now",
    "not connected): the law estimates it from qdot;",
    "corrects the estimate to the torque acting now",
];

/// The scenario `text`, written as `name`.toml into `folder` and loaded,
/// with the controller FMU packaged for it and its arm FMU, loaded.
fn scenario_pair(
    folder: &Path,
    name: &str,
    text: &str,
) -> (
    finite_time_controller::scenario::Scenario,
    ftc_master::Fmu,
    ftc_master::Fmu,
) {
    use finite_time_controller::cosimulation::{controller_fmu_for, FmiVersion};
    let path = folder.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let scenario = finite_time_controller::scenario::Scenario::load(&path).unwrap();
    let (controller_fmu, arm_fmu) = pair_fmus(folder, &scenario, |path| {
        std::fs::write(
            path,
            controller_fmu_for(&scenario, FmiVersion::Two).unwrap(),
        )
        .unwrap()
    });
    (scenario, controller_fmu, arm_fmu)
}

/// The controller FMU initialized with `scenario`'s parameters and start
/// torque.
fn initialized_controller<'f>(
    fmu: &'f ftc_master::Fmu,
    scenario: &finite_time_controller::scenario::Scenario,
) -> ftc_master::Slave<'f> {
    use finite_time_controller::cosimulation::ControllerFmu;
    match ControllerFmu::Fmi2(fmu).initialized(&scenario.parameters, &scenario.config.v0) {
        Ok(ftc_master::Member::Fmi2(controller)) => controller,
        _ => panic!("{}: the controller FMU initializes", scenario.name),
    }
}

/// Each change followed within `within` s, with the warnings that say
/// `warned`, in that order (after printing what `arm`'s loop gave).
fn assert_followed(followed: &Followed, within: f64, warned: &[&str], arm: &str) {
    let Followed {
        delays,
        warnings,
        late,
        largest_step,
    } = followed;
    println!("{arm}: followed after {delays:?} s; {} warnings: {warnings:#?}; ||e|| on [5, 6] s {late:.2e}, largest torque step {largest_step:.3} N m", warnings.len());
    for delay in delays {
        assert!(delay.is_some_and(|d| d <= within), "{arm}: {delays:?}");
    }
    assert_eq!(warnings.len(), warned.len(), "{arm}: {warnings:?}");
    for (warning, says) in warnings.iter().zip(warned) {
        assert!(warning.contains(says), "{arm}: {warning}");
    }
}

/// A master that changes its order at 2 s and stops handing `qddot` at 4 s,
/// on the 2-DOF pair of FMUs: the controller's `acceleration_in_force`
/// follows each change within 50 ms, logs a warning for each, and the loop
/// stays on the reference.
#[test]
fn a_master_that_changes_its_order_and_disconnects_qddot_is_followed() {
    use finite_time_controller::scenario::Scenario;

    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = Scenario::load(&root.join("examples/scenarios/two_link_sines.json")).unwrap();
    let folder = tempfile::tempdir().unwrap();
    let (controller_fmu, arm_fmu) = pair_fmus(folder.path(), &scenario, |path| {
        ftc_packaging::write_fmu(2, path).unwrap()
    });
    let (controller, arm) = (
        common::initialized(&controller_fmu),
        common::initialized(&arm_fmu),
    );
    let followed =
        through_a_changing_master(3.0, &scenario, &controller, &controller_fmu, &arm, &arm_fmu);
    // The manual quotes: followed within 4 ms, the estimate corrected 10 ms
    // after qddot is gone, 0.24 N m, 1.36e-5 on [5, 6] s.
    assert_followed(&followed, 0.012, &CHANGES, "2-DOF");
    assert_at(
        followed.late,
        1.36e-5,
        "followed, qddot disconnected at 4 s",
    );
    let largest_step = followed.largest_step;
    assert!(largest_step <= 1.5 * 0.24, "{largest_step} N m");
}

/// The same master on the Panda and the UR5, their nominal models packaged
/// in the controller FMU and their scenarios' start torques: each change is
/// followed within 3 ms, where the correlations alone had left the
/// correction of Jacobi order in force under dependency order and lost the
/// Panda 31 ms after the change, and the loop tracks as it does without
/// `qddot` once it is gone.
#[test]
fn a_changing_master_is_followed_on_arms_with_a_nominal_model() {
    for (robot, quoted) in [("panda", 4.54e-4), ("ur5", 3.55e-4)] {
        followed_with_a_nominal_model(robot, quoted);
    }
}

fn followed_with_a_nominal_model(robot: &str, quoted: f64) {
    let folder = tempfile::tempdir().unwrap();
    let (scenario, controller_fmu, arm_fmu) =
        scenario_pair(folder.path(), robot, &common::urdf_arm(robot));
    let controller = initialized_controller(&controller_fmu, &scenario);
    let arm = common::initialized(&arm_fmu);
    let followed =
        through_a_changing_master(0.0, &scenario, &controller, &controller_fmu, &arm, &arm_fmu);
    assert_followed(&followed, 0.0035, &CHANGES[..2], robot);
    assert_at(
        followed.late,
        quoted,
        &format!("{robot}, followed, qddot disconnected at 4 s"),
    );
}

/// How a hand-written master couples the law with an arm.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Master {
    /// Read every output, set every input, step both: the arm holds the
    /// torque handed out at the point, its `q''` is under the one before.
    Jacobi,
    /// The torque set first, then `q''` read under it (OMSimulator's).
    DependencyOrder,
    /// The controller stepped first, the arm then under the torque just
    /// computed.
    GaussSeidel,
    /// The controller stepped first, the arm ramping from the last torque
    /// at the output's derivative (first-order hold).
    Ramped,
}

/// The torque output in force after each step under the master `master_at`
/// gives for each time, with `torque_output` declared, on an arm of constant
/// inertia `diag(1, 2)` with its nominal `M_hat` 10 % heavy, tracking sines
/// from their start for `duration`; and `max ||e||` over its second half.
fn torque_outputs_in_force(
    master_at: impl Fn(f64) -> Master,
    duration: f64,
    inertia: ftc_law::InertiaEstimate,
    torque_output: ftc_law::TorqueOutput,
) -> (Vec<(f64, ftc_law::TorqueOutput)>, f64) {
    use ftc_law::{AccelerationSource, AccelerationTiming, Controller, Discretization, Parameters};
    let inverse = [1.0, 0.5];
    let m_hat = [1.1, 0.0, 0.0, 2.2];
    let mut parameters = Parameters {
        inertia_estimate: inertia,
        rho_model: 0.2,
        acceleration_timing: AccelerationTiming::Inferred,
        discretization: Discretization::Inferred,
        torque_output,
        ..Parameters::default()
    };
    parameters.estimation.acceleration = AccelerationSource::Inferred;
    let mut controller = Controller::new(&parameters, &[0.0, 0.0]).unwrap();
    let accel = |torque: &[f64]| [inverse[0] * torque[0], inverse[1] * torque[1]];
    let h = 1e-3;
    let (mut q, mut qdot) = ([0.0; 2], [0.5, 0.6]);
    let mut held = controller.torque().to_vec();
    let (mut late, mut outputs) = (0.0f64, Vec::new());
    for k in 0..(duration / h).round() as usize {
        let t = k as f64 * h;
        let master = master_at(t);
        let handed_out = controller.torque().to_vec();
        if master == Master::DependencyOrder {
            held.clone_from(&handed_out);
        }
        let qddot = accel(&held);
        let q_d = common::step_on_two_sines(&mut controller, t, [&q, &qdot, &qddot], &m_hat, h);
        let slope = match master {
            Master::Jacobi => {
                held = handed_out;
                [0.0; 2]
            }
            Master::DependencyOrder => [0.0; 2],
            Master::GaussSeidel => {
                held = controller.torque().to_vec();
                [0.0; 2]
            }
            Master::Ramped => {
                held = handed_out;
                let vdot = &controller.report().vdot;
                [vdot[0], vdot[1]]
            }
        };
        let (a, jerk) = (accel(&held), accel(&slope));
        for i in 0..2 {
            q[i] += h * qdot[i] + h * h / 2.0 * a[i] + h * h * h / 6.0 * jerk[i];
            qdot[i] += h * a[i] + h * h / 2.0 * jerk[i];
        }
        if master == Master::Ramped {
            for (y, s) in held.iter_mut().zip(slope) {
                *y += h * s;
            }
        }
        outputs.push((t + h, controller.torque_output_in_force()));
        if t >= duration / 2.0 {
            let e = ((q[0] - q_d[0]).powi(2) + (q[1] - q_d[1]).powi(2)).sqrt();
            late = late.max(e);
        }
    }
    (outputs, late)
}

/// The torque output in force after 1 s under `master`, and `max ||e||` on
/// [0.5, 1] s.
fn torque_output_in_force(
    master: Master,
    inertia: ftc_law::InertiaEstimate,
    torque_output: ftc_law::TorqueOutput,
) -> (ftc_law::TorqueOutput, f64) {
    let (outputs, late) = torque_outputs_in_force(|_| master, 1.0, inertia, torque_output);
    (outputs.last().expect("steps were taken").1, late)
}

/// Under a master that holds the torque the law tells which one the arm
/// holds and hands out the mean that hold calls for; under one that ramps it
/// (where a held mean makes small jumps of its own, which the evidence
/// cannot tell from a hold) the loop is as good as with the torque reached
/// declared. With the scalar estimate the output is the torque reached.
#[test]
fn the_torque_the_arm_holds_is_inferred_and_decides_the_output() {
    use ftc_law::{InertiaEstimate, TorqueOutput};
    for (master, expected) in [
        (Master::Jacobi, Some(TorqueOutput::HeldMean)),
        (Master::DependencyOrder, Some(TorqueOutput::HeldMean)),
        (Master::GaussSeidel, Some(TorqueOutput::StepMean)),
        (Master::Ramped, None),
    ] {
        let (output, late) =
            torque_output_in_force(master, InertiaEstimate::Model, TorqueOutput::Inferred);
        let (_, declared) = torque_output_in_force(
            master,
            InertiaEstimate::Model,
            expected.unwrap_or(TorqueOutput::Reached),
        );
        println!(
            "{master:?}: {output:?}, max ||e|| on [0.5, 1] s {late:.2e}, declared {declared:.2e}"
        );
        if let Some(expected) = expected {
            assert_eq!(output, expected, "{master:?}");
        }
        assert!(
            late <= 1.5 * declared,
            "{master:?}: {late:e} against {declared:e}"
        );
        let (scalar, _) =
            torque_output_in_force(master, InertiaEstimate::Scalar, TorqueOutput::Inferred);
        assert_eq!(scalar, TorqueOutput::Reached, "{master:?}, scalar estimate");
    }
}

/// A master that turns from Jacobi to Gauss-Seidel order at 0.5 s and to
/// dependency order at 1 s: the output follows each change within a few
/// steps and keeps it.
#[test]
fn the_torque_output_follows_a_master_that_changes_its_order() {
    use ftc_law::{InertiaEstimate, TorqueOutput};
    let master_at = |t: f64| match t {
        t if t < 0.5 => Master::Jacobi,
        t if t < 1.0 => Master::GaussSeidel,
        _ => Master::DependencyOrder,
    };
    let (outputs, late) = torque_outputs_in_force(
        master_at,
        1.5,
        InertiaEstimate::Model,
        TorqueOutput::Inferred,
    );
    let at = |t: f64| {
        outputs
            .iter()
            .find(|(time, _)| *time >= t)
            .map(|(_, output)| *output)
    };
    let followed_after = |switch: f64, expected: TorqueOutput| {
        outputs
            .iter()
            .find(|(t, output)| *t > switch && *output == expected)
            .map(|(t, _)| t - switch)
    };
    let delays = [
        followed_after(0.5, TorqueOutput::StepMean),
        followed_after(1.0, TorqueOutput::HeldMean),
    ];
    println!("followed after {delays:?} s; max ||e|| on [0.75, 1.5] s {late:.2e}");
    // docs/law.md quotes 3 and 2 ms.
    for (delay, quoted) in delays.into_iter().zip([0.003, 0.002]) {
        assert!(delay.is_some_and(|d| d <= 1.5 * quoted), "{delays:?}");
    }
    for (t, expected) in [
        (0.45, TorqueOutput::HeldMean),
        (0.55, TorqueOutput::StepMean),
        (0.95, TorqueOutput::StepMean),
        (1.05, TorqueOutput::HeldMean),
        (1.5, TorqueOutput::HeldMean),
    ] {
        assert_eq!(at(t), Some(expected), "at {t} s");
    }
    assert!(late < 1e-3, "{late:e}");
}

/// Under a first-order hold the pair's masters pass `v`'s derivative on and
/// the arm FMU ramps the torque: with the defaults, `qddot` connected and
/// not, docs/manual.md's figures (its 2-DOF rows are of the arm without this
/// one's disturbance). Gauss-Seidel's ramp is the tool's
/// own loop's, so its figure is that loop's to rounding. Under the Jacobi
/// master an arm with a nominal model is handed the mean to hold, with no
/// rate, so the hold does not matter: the run is the zero-order one bit for
/// bit.
#[test]
fn a_master_that_ramps_the_torque_is_followed_with_the_defaults() {
    let folder = tempfile::tempdir().unwrap();
    let (panda, ur5) = (common::urdf_arm("panda"), common::urdf_arm("ur5"));
    let masters = ["jacobi", "gauss-seidel", "dependency-order"];
    // Per master: qddot connected, then not.
    let rows: [(&str, &str, [f64; 3], [f64; 3]); 4] = [
        (
            "2-DOF",
            TWO_LINK,
            [1.84e-7, 1.40e-7, 1.75e-7],
            [8.73e-7, 6.83e-6, 8.73e-7],
        ),
        (
            "7-joint",
            SEVEN_LINK,
            [5.05e-5, 5.03e-5, 5.05e-5],
            [5.89e-5, 5.88e-5, 5.89e-5],
        ),
        (
            "Panda",
            &panda,
            [3.48e-6, 1.82e-7, 1.19e-6],
            [4.60e-4, 4.60e-4, 4.60e-4],
        ),
        (
            "UR5",
            &ur5,
            [3.83e-6, 8.79e-8, 5.26e-7],
            [3.58e-4, 3.58e-4, 3.58e-4],
        ),
    ];
    for (arm, scenario, connected, not_connected) in rows {
        let ramped = scenario.replace("hold = \"zero-order\"", "hold = \"first-order\"");
        assert_ne!(ramped, scenario, "{arm}: the scenario states its hold");
        for (k, master) in masters.into_iter().enumerate() {
            for (qddot, quoted) in [
                ("connected", connected[k]),
                ("not-connected", not_connected[k]),
            ] {
                let cosimulation = format!("master = \"{master}\"\nqddot = \"{qddot}\"");
                let late = late_error(folder.path(), &ramped, &cosimulation, "");
                assert_at(
                    late,
                    quoted,
                    &format!("{arm}, {master}, first-order hold, qddot {qddot}"),
                );
            }
        }
        let in_process = late_error(folder.path(), &ramped, "master = \"in-process\"", "");
        let gauss_seidel = late_error(folder.path(), &ramped, "master = \"gauss-seidel\"", "");
        assert!(
            (gauss_seidel - in_process).abs() <= 1e-6 * in_process,
            "{arm}: Gauss-Seidel {gauss_seidel:e}, the tool's loop {in_process:e}"
        );
        if scenario.contains("[model]") {
            let held = late_error(folder.path(), scenario, "master = \"jacobi\"", "");
            let ramps = late_error(folder.path(), &ramped, "master = \"jacobi\"", "");
            assert_eq!(
                ramps.to_bits(),
                held.to_bits(),
                "{arm}: Jacobi, {ramps:e} ramped, {held:e} held"
            );
        }
    }
}

/// What a master that steps in Jacobi order, as a Gauss-Seidel master that
/// steps the controller first from 2 s, and in Jacobi order again from 4 s,
/// never handing `qddot`, got on `scenario`'s arm: how long after each
/// change `acceleration_in_force` read 3, 4 and 3 (and kept it for a
/// second), `max ||e||` on [1, 2], [3, 4] and [5, 6] s, and the largest
/// torque step after the first 10 ms.
fn without_qddot_through_a_changing_order(
    scenario: &finite_time_controller::scenario::Scenario,
    controller: &ftc_master::Slave,
    controller_fmu: &ftc_master::Fmu,
    arm: &ftc_master::Slave,
    arm_fmu: &ftc_master::Fmu,
) -> ([Option<f64>; 3], [f64; 3], f64) {
    use ftc_sim::reference::{Reference, ReferenceSample};

    let n = scenario.dof();
    let PairReferences {
        arm_state,
        arm_v,
        inputs,
        torque,
        in_force,
        ..
    } = PairReferences::of(controller_fmu, arm_fmu, n);

    let h = 1e-3;
    let (mut state, mut v) = (vec![0.0; 2 * n], vec![0.0; n]);
    let mut r = ReferenceSample::zeros(n);
    let (mut record, mut errors) = (Record::default(), [0.0f64; 3]);
    let unconnected = vec![0.0; n];
    for k in 0..6000 {
        let t = k as f64 * h;
        arm.get_real(&arm_state, &mut state).unwrap();
        scenario.trajectory.sample_into(t, &mut r);
        let values = controller_inputs(&state, &unconnected, &r);
        if (2.0..4.0).contains(&t) {
            controller.set_real(&inputs, &values).unwrap();
            controller.do_step(t, h).unwrap();
            controller.get_real(&torque, &mut v).unwrap();
            arm.set_real(&arm_v, &v).unwrap();
        } else {
            controller.get_real(&torque, &mut v).unwrap();
            arm.set_real(&arm_v, &v).unwrap();
            controller.set_real(&inputs, &values).unwrap();
            controller.do_step(t, h).unwrap();
        }
        arm.do_step(t, h).unwrap();
        record.after_step(t, h, controller, in_force, &v);
        let e = distance(&state[..n], &r.q);
        for (window, late) in errors.iter_mut().enumerate() {
            if (1.0 + 2.0 * window as f64..2.0 + 2.0 * window as f64).contains(&t) {
                *late = late.max(e);
            }
        }
    }
    (
        [
            record.followed_at(0.0, 3.0),
            record.followed_at(2.0, 4.0),
            record.followed_at(4.0, 3.0),
        ],
        errors,
        record.largest_step,
    )
}

/// The 7-joint arm with the scalar estimate and no `qddot`, under a master
/// that changes its order at 2 s and back at 4 s: the estimate is corrected
/// to the torque acting now while the arm holds the torque handed out, has
/// the jumps of the torque each step computes taken out while it holds that
/// torque, each change is followed within 50 ms, and the arm is not lost.
#[test]
fn an_arm_without_qddot_is_followed_when_the_master_changes_its_order() {
    let folder = tempfile::tempdir().unwrap();
    let (scenario, controller_fmu, arm_fmu) =
        scenario_pair(folder.path(), "seven_link", SEVEN_LINK);
    let controller = initialized_controller(&controller_fmu, &scenario);
    let arm = common::initialized(&arm_fmu);
    let (delays, errors, largest_step) = without_qddot_through_a_changing_order(
        &scenario,
        &controller,
        &controller_fmu,
        &arm,
        &arm_fmu,
    );
    println!("followed after {delays:?} s; ||e|| on [1, 2], [3, 4], [5, 6] s {errors:?}; largest torque step {largest_step:.3} N m");
    // The manual quotes: the estimate corrected after 11 ms, its jumps taken
    // out 8 ms after the order changed, corrected again 8 ms after it
    // changed back; 5.30e-5 on [3, 4] s, 5.63e-5 on [5, 6] s; the largest
    // torque step 2.95 N m, the start's.
    let [corrected, of_the_step, corrected_again] = delays;
    assert!(corrected.is_some_and(|d| d <= 0.015), "{delays:?}");
    assert!(of_the_step.is_some_and(|d| d <= 0.011), "{delays:?}");
    assert!(corrected_again.is_some_and(|d| d <= 0.012), "{delays:?}");
    assert_at(
        errors[1],
        5.30e-5,
        "7-link, qddot not connected, Gauss-Seidel from 2 s",
    );
    assert_at(
        errors[2],
        5.63e-5,
        "7-link, qddot not connected, order changed back at 4 s",
    );
    assert!(largest_step <= 1.5 * 2.95, "{largest_step} N m");
}
