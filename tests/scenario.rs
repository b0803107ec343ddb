//! Scenario files: the example files load, and every kind of mistake is
//! refused with the file, the key and the reason.

use finite_time_controller::scenario::{Arm, Scenario, ScenarioError};
use ftc_law::{Discretization, InertiaEstimate, Parameters};
use ftc_sim::plant::PlanarArm;
use ftc_sim::reference::Reference;
use ftc_sim::{Hold, StepSchedule};
use std::path::{Path, PathBuf};

const MINIMAL: &str = r#"
duration = 2.0
[arm]
kind = "two-link"
[trajectory]
kind = "sines"
amplitudes = [0.5, 0.4]
frequencies = [1.0, 1.5]
"#;

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios")
}

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(text, "toml", Path::new("my.toml"))
}

/// A scenario text that must be refused at `key` with a reason containing
/// `reason`, the error naming the file `my.toml`.
fn refused(text: &str, key: &str, reason: &str) -> ScenarioError {
    let error = parse(text).expect_err(&format!("accepted:\n{text}"));
    assert_eq!(error.file, Path::new("my.toml"));
    assert_eq!(error.key, key, "{error}");
    assert!(error.reason.contains(reason), "{error}");
    let shown = error.to_string();
    assert!(
        shown.starts_with("my.toml") && shown.contains(reason),
        "{shown}"
    );
    error
}

#[test]
fn example_scenarios_load() {
    let three = Scenario::load(&examples().join("three_link.toml")).unwrap();
    assert_eq!(three.dof(), 3);
    assert_eq!(three.config.hold, Hold::FirstOrder);
    // [bounds] replaced the 2-DOF defaults by the arm's own.
    assert_ne!(
        three.parameters.lambda_max_inv_m,
        Parameters::default().lambda_max_inv_m
    );
    let json = Scenario::load(&examples().join("two_link_sines.json")).unwrap();
    assert_eq!(json.config.hold, Hold::ZeroOrder);
    assert_eq!(json.config.q0, vec![0.3, -0.4]);
    let sampled = Scenario::load(&examples().join("sampled_path.toml")).unwrap();
    assert_eq!(sampled.parameters.inertia_estimate, InertiaEstimate::Model);
    let (Arm::Planar(arm), Some(Arm::Planar(model))) = (&sampled.arm, &sampled.nominal) else {
        panic!("a planar arm with a planar nominal model");
    };
    assert!((model.links[0].mass - 0.9 * arm.links[0].mass).abs() < 1e-12);
    assert!(sampled.trajectory.sample(3.0).q[0].abs() > 0.0);
}

#[test]
fn defaults_fill_what_a_file_leaves_out() {
    let scenario = parse(MINIMAL).unwrap();
    assert_eq!(scenario.name, "my");
    assert_eq!(scenario.config.steps, StepSchedule::Fixed(1e-3));
    assert_eq!(scenario.config.substeps, 4);
    // Without a hold the tool's loop ramps the torque and a pair holds it.
    // A mean to hold is handed out with no rate, so either takes it.
    assert_eq!(scenario.config.hold, Hold::FirstOrder);
    assert_eq!(scenario.pair_hold, Hold::ZeroOrder);
    let held_mean = "[controller]\ntorque_output = \"held-mean\"\n";
    assert!(parse(&format!("{MINIMAL}{held_mean}")).is_ok());
    assert!(parse(&format!(
        "{MINIMAL}{held_mean}[cosimulation]\nmaster = \"in-process\"\n"
    ))
    .is_ok());
    assert_eq!(
        scenario.parameters,
        ftc_fmu::parameters::start_parameters(false)
    );
    // The arm starts on the trajectory, at rest torque 0.
    let start = scenario.trajectory.sample(0.0);
    assert_eq!(scenario.config.q0, start.q);
    assert_eq!(scenario.config.qdot0, start.qdot);
    assert_eq!(scenario.dof(), 2);
}

#[test]
fn parameters_accept_numbers_and_names() {
    let scenario = parse(&format!(
        "{MINIMAL}\n[controller]\ndiscretization = \"explicit\"\nk1 = 100\neta = 0.5\na = 5\nb = 7\n"
    ))
    .unwrap();
    assert_eq!(scenario.parameters.discretization, Discretization::Explicit);
    assert_eq!(scenario.parameters.k1, 100.0);
    assert_eq!((scenario.parameters.a, scenario.parameters.b), (5, 7));
}

#[test]
fn syntax_errors_give_the_line() {
    let error = parse("duration = 2.0\n[arm\nkind = 1\n").unwrap_err();
    assert_eq!(error.position.map(|p| p.0), Some(2), "{error}");
    let error = Scenario::parse(
        "{\"duration\": 2.0,\n \"arm\": }",
        "json",
        Path::new("s.json"),
    )
    .unwrap_err();
    assert_eq!(error.position.map(|p| p.0), Some(2), "{error}");
}

#[test]
fn unknown_and_missing_keys_are_refused() {
    refused(
        &format!("duraton = 3.0\n{MINIMAL}"),
        "duraton",
        "unknown field `duraton`",
    );
    refused(
        &format!("{MINIMAL}\nduraton = 3.0\n"),
        "trajectory.duraton",
        "unknown field `duraton`",
    );
    refused(
        &MINIMAL.replace("kind = \"two-link\"", "kind = \"two-link\"\nlenght = 1.0"),
        "arm.lenght",
        "unknown field `lenght`",
    );
    refused(
        &MINIMAL.replace("duration = 2.0\n", ""),
        "",
        "missing field `duration`",
    );
    refused(
        &MINIMAL.replace("\"two-link\"", "\"scara\""),
        "arm.kind",
        "unknown variant `scara`",
    );
    refused(
        &format!("{MINIMAL}\n[controller]\nkappa = 1.0\n"),
        "controller.kappa",
        "unknown parameter",
    );
}

#[test]
fn wrong_types_name_the_key() {
    let error = refused(
        &MINIMAL.replace("duration = 2.0", "duration = \"two\""),
        "duration",
        "expected f64",
    );
    assert!(error.position.is_some());
    refused(
        &MINIMAL.replace("amplitudes = [0.5, 0.4]", "amplitudes = [0.5, \"x\"]"),
        "trajectory.amplitudes[1]",
        "expected f64",
    );
    refused(
        &format!("{MINIMAL}\n[controller]\na = 7.5\n"),
        "controller.a",
        "expected a whole number",
    );
    refused(
        &format!("{MINIMAL}\n[controller]\nk1 = \"fast\"\n"),
        "controller.k1",
        "expected a number",
    );
    refused(
        &format!("{MINIMAL}\n[controller]\ndiscretization = \"implicitly\"\n"),
        "controller.discretization",
        "\"implicit\" (or 0) or \"explicit\" (or 1)",
    );
}

#[test]
fn values_out_of_range_are_refused() {
    refused(
        &MINIMAL.replace("duration = 2.0", "duration = -1.0"),
        "duration",
        "expected a finite number > 0",
    );
    refused(
        &format!("step = 3.0\n{MINIMAL}"),
        "step",
        "longer than duration",
    );
    refused(
        &format!("substeps = 0\n{MINIMAL}"),
        "substeps",
        "at least 1",
    );
    refused(
        &format!("{MINIMAL}\n[controller]\na = 4\n"),
        "controller.a",
        "positive odd integer",
    );
    refused(
        &format!("{MINIMAL}\n[controller]\nk1 = 2000.0\n"),
        "controller.k1, controller.k2, controller.k3",
        "Hurwitz",
    );
    refused(
        &format!("{MINIMAL}\n[noise]\nposition = -1e-3\n"),
        "noise.position",
        ">= 0",
    );
    refused(
        &format!("{MINIMAL}\n[bounds]\nmargin = 0.5\n"),
        "bounds.margin",
        ">= 1",
    );
    let planar = MINIMAL.replace(
        "kind = \"two-link\"",
        "kind = \"planar\"\nlinks = [{ mass = 1.0, length = 0.5 }, { mass = 0.0, length = 0.5 }]",
    );
    refused(&planar, "arm.links[1].mass", "> 0");
    refused(
        &format!("hold = \"zero-order\"\n{MINIMAL}\n[cosimulation]\nmaster = \"gauss-seidel\"\n[controller]\ntorque_output = 1\n"),
        "controller.torque_output",
        "set torque_output = \"step-mean\" or \"inferred\"",
    );
    refused(
        &format!("hold = \"zero-order\"\n{MINIMAL}\n[controller]\ntorque_output = \"step-mean\"\n"),
        "controller.torque_output",
        "set torque_output = \"held-mean\" or \"inferred\"",
    );
    refused(
        &format!("{MINIMAL}\n[initial]\nv = \"hanging\"\n"),
        "initial.v",
        "expected 2 torques or \"gravity\"",
    );
}

/// `v = "gravity"` starts the torque at the gravity torque of the initial
/// posture: the arm's own, not zero.
#[test]
fn the_torque_can_start_at_gravity() {
    let scenario = parse(&format!(
        "{MINIMAL}\n[initial]\nq = [0.3, -0.2]\nv = \"gravity\"\n"
    ))
    .unwrap();
    let gravity = scenario.arm.plant().gravity(&[0.3, -0.2]);
    assert_eq!(scenario.config.v0, gravity.as_slice());
    assert!(
        scenario.config.v0.iter().all(|v| v.abs() > 0.1),
        "{:?}",
        scenario.config.v0
    );
}

#[test]
fn dimensions_must_match_the_arm() {
    refused(
        &MINIMAL.replace("amplitudes = [0.5, 0.4]", "amplitudes = [0.5]"),
        "trajectory.amplitudes",
        "has 1 entries; the arm has 2 joints",
    );
    refused(
        &format!("{MINIMAL}\n[initial]\nq = [0.0, 0.0, 0.0]\n"),
        "initial.q",
        "has 3 entries",
    );
    refused(
        &format!("{MINIMAL}\n[disturbance]\namplitudes = [1.0]\n"),
        "disturbance.amplitudes",
        "has 1 entries",
    );
}

#[test]
fn fields_of_another_kind_are_refused() {
    refused(
        &MINIMAL.replace("kind = \"two-link\"", "kind = \"two-link\"\njoints = 3"),
        "arm.joints",
        "does not apply to kind = \"two-link\"",
    );
    refused(
        &MINIMAL.replace("kind = \"sines\"", "kind = \"sines\"\ngoal = [1.0, 1.0]"),
        "trajectory.goal",
        "does not apply to kind = \"sines\"",
    );
    refused(
        &MINIMAL.replace("kind = \"two-link\"", "kind = \"tapered\"\njoints = 3"),
        "arm.base_mass",
        "is required for kind = \"tapered\"",
    );
}

#[test]
fn csv_trajectories_are_checked() {
    let folder = tempfile::tempdir().unwrap();
    let scenario_path = folder.path().join("s.toml");
    let text = MINIMAL.replace(
        "kind = \"sines\"\namplitudes = [0.5, 0.4]\nfrequencies = [1.0, 1.5]",
        "kind = \"csv\"\nfile = \"q.csv\"",
    );
    std::fs::write(&scenario_path, text).unwrap();
    let write = |csv: &str| {
        std::fs::write(folder.path().join("q.csv"), csv).unwrap();
        Scenario::load(&scenario_path)
    };
    let good: String = std::iter::once("t,q1,q2\n".to_string())
        .chain((0..=30).map(|k| format!("{},{},{}\n", k as f64 * 0.1, 0.1 * k as f64, 0.0)))
        .collect();
    assert_eq!(write(&good).unwrap().dof(), 2);
    let cases = [
        ("t,q1,q2\n0,0,0\n1,0\n", "line 3: 2 values; expected 3"),
        ("0,0,0\n1,x,0\n", "line 2: \"1,x,0\" is not all numbers"),
        (
            "0,0,0\n1,0,0\n",
            "spans t = 0 to 1 s; the run needs 0 to 2 s",
        ),
        ("0,0,0\n2,0,0\n1,0,0\n3,0,0\n", "increase strictly"),
    ];
    for (csv, reason) in cases {
        let error = write(csv).unwrap_err();
        assert_eq!(error.key, "trajectory.file", "{error}");
        assert!(error.reason.contains(reason), "{csv:?}: {error}");
        assert_eq!(error.file, scenario_path);
    }
    std::fs::remove_file(folder.path().join("q.csv")).unwrap();
    let error = Scenario::load(&scenario_path).unwrap_err();
    assert!(error.reason.contains("cannot read"), "{error}");
}

#[test]
fn unreadable_files_and_formats_are_refused() {
    let error = Scenario::load(Path::new("no/such/file.toml")).unwrap_err();
    assert!(error.reason.starts_with("cannot read"), "{error}");
    let error = Scenario::parse(MINIMAL, "yaml", Path::new("s.yaml")).unwrap_err();
    assert!(
        error.reason.contains("expected a .toml or .json file"),
        "{error}"
    );
}

/// `[model]`: one mass factor for every body, one per body, or one per body
/// drawn from a band with a seed.
#[test]
fn nominal_models_scale_each_body_or_draw_from_a_band() {
    let with_model = |model: &str| parse(&format!("{MINIMAL}\n[model]\n{model}\n"));
    let ratios = |scenario: &Scenario| -> Vec<f64> {
        let (Arm::Planar(arm), Some(Arm::Planar(model))) = (&scenario.arm, &scenario.nominal)
        else {
            panic!("a planar arm with a planar nominal model");
        };
        arm.links
            .iter()
            .zip(&model.links)
            .map(|(a, m)| m.mass / a.mass)
            .collect()
    };
    let per_body = ratios(&with_model("mass_scale = [1.2, 0.8]").unwrap());
    assert!((per_body[0] - 1.2).abs() < 1e-12 && (per_body[1] - 0.8).abs() < 1e-12);
    let band =
        |seed: u64| ratios(&with_model(&format!("mass_band = [0.9, 1.1]\nseed = {seed}")).unwrap());
    let (first, again, other) = (band(4), band(4), band(5));
    assert_eq!(first, again, "the same seed draws the same model");
    assert_ne!(first, other);
    assert!(first.iter().all(|r| (0.9..=1.1).contains(r)), "{first:?}");

    let section = |model: &str| format!("{MINIMAL}\n[model]\n{model}\n");
    refused(
        &section("mass_scale = [1.2]"),
        "model.mass_scale",
        "has 1 entries; the arm has 2 joints",
    );
    refused(
        &section("mass_scale = [1.2, -0.8]"),
        "model.mass_scale[1]",
        "expected a finite number > 0",
    );
    refused(
        &section("mass_scale = 1.1\nmass_band = [0.9, 1.1]"),
        "model",
        "gives both mass_scale and mass_band",
    );
    refused(
        &section("mass_band = [1.2, 0.8]"),
        "model.mass_band",
        "expected 0 < low <= high",
    );
    refused(
        &section("seed = 1"),
        "model",
        "expected mass_scale or mass_band",
    );
}

/// The true arm of the minimal scenario with `arm_keys` added to its `[arm]`
/// section and a `[model]` of scale 1, and the arm the section describes.
/// Asserts what every such scenario keeps: the nominal model is the
/// described arm, and the arm FMU gets the true arm.
fn true_and_described(arm_keys: &str) -> (PlanarArm, PlanarArm) {
    let text = MINIMAL.replace(
        "kind = \"two-link\"",
        &format!("kind = \"two-link\"\n{arm_keys}"),
    );
    let scenario = parse(&format!("{text}\n[model]\nmass_scale = 1.0\n")).unwrap();
    let plain = parse(MINIMAL).unwrap();
    let (Arm::Planar(arm), Some(Arm::Planar(model)), Arm::Planar(described)) =
        (&scenario.arm, &scenario.nominal, &plain.arm)
    else {
        panic!("planar arms");
    };
    assert_eq!(
        model.links, described.links,
        "the nominal model is the described arm's"
    );
    let ftc_sim::arm::ArmDefinition::Planar(packaged) = &scenario.arm_definition else {
        panic!("a planar definition");
    };
    assert_eq!(&packaged.links, &arm.links, "the arm FMU gets the true arm");
    (arm.clone(), described.clone())
}

/// `[arm] mass_scales` makes the true arm heavier or lighter than the arm the
/// section describes, while a `[model]` stays relative to the described arm:
/// a nominal model fixed while the true arm varies, as in a campaign.
#[test]
fn the_true_arm_can_be_scaled_apart_from_its_nominal_model() {
    let (arm, described) = true_and_described("mass_scales = [1.3, 0.7]");
    let ratios: Vec<f64> = arm
        .links
        .iter()
        .zip(&described.links)
        .map(|(a, p)| a.mass / p.mass)
        .collect();
    assert!(
        (ratios[0] - 1.3).abs() < 1e-12 && (ratios[1] - 0.7).abs() < 1e-12,
        "{ratios:?}"
    );
    let offset = parse(&format!("{MINIMAL}\n[initial]\nerror = [0.1, -0.2]\n")).unwrap();
    let start = parse(MINIMAL).unwrap().trajectory.sample(0.0).q;
    assert_eq!(offset.config.q0, vec![start[0] + 0.1, start[1] - 0.2]);
    refused(
        &MINIMAL.replace(
            "kind = \"two-link\"",
            "kind = \"two-link\"\nmass_scales = [1.3]",
        ),
        "arm.mass_scales",
        "has 1 entries",
    );
}

/// `[arm] payload`: a point mass the true arm carries at its last link's
/// tip, unknown to the nominal model, and in the arm FMU's definition.
#[test]
fn the_true_arm_can_carry_a_payload() {
    let (arm, described) = true_and_described("payload = 0.5");
    let (tip, bare_tip) = (arm.links.last().unwrap(), described.links.last().unwrap());
    assert!((tip.mass - bare_tip.mass - 0.5).abs() < 1e-12);
    assert!(tip.center_of_mass > bare_tip.center_of_mass && tip.inertia > bare_tip.inertia);
    refused(
        &MINIMAL.replace(
            "kind = \"two-link\"",
            "kind = \"two-link\"\npayload = 0.5\npayload_at = [0.0, 0.0, 0.1]",
        ),
        "arm.payload_at",
        "is for URDF arms",
    );
    refused(
        &MINIMAL.replace("kind = \"two-link\"", "kind = \"two-link\"\npayload = -1.0"),
        "arm.payload",
        "expected a finite mass >= 0",
    );
}
