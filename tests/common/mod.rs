//! Scenarios shared by the integration tests.
#![allow(dead_code)]

pub mod fmi3_calls;
pub mod robots;

use ftc_law::{Controller, Discretization, Parameters};
use ftc_sim::plant::PlanarArm;
use ftc_sim::reference::Sinusoids;
use ftc_sim::{simulate, Hold, SimConfig, Trace};

pub fn section7_parameters(discretization: Discretization) -> Parameters {
    Parameters {
        discretization,
        ..Parameters::default()
    }
}

/// docs/law.md section 7 through the library.
pub fn section7_run(discretization: Discretization, hold: Hold) -> Trace {
    let mut controller =
        Controller::new(&section7_parameters(discretization), &[0.0, 0.0]).unwrap();
    simulate(
        &mut controller,
        &PlanarArm::section7(),
        &Sinusoids::section7(),
        &SimConfig::section7(hold),
    )
    .unwrap()
}

use ftc_sim::bounds::{self, ArmBounds};
use ftc_sim::plant::Plant;

/// Parameters for an arm from its sampled bounds (400 samples, a 1.2 margin)
/// and its disturbance's derivative bound over `horizon`.
pub fn parameters_for(arm: &PlanarArm, horizon: f64) -> (Parameters, ArmBounds) {
    bounds::parameters_for(arm, horizon, 400, 1.2, &Parameters::default())
}

/// A 7-link arm whose links taper gently; its rotor inertias keep M well
/// conditioned, so the scalar estimate works.
pub fn seven_link_arm() -> PlanarArm {
    PlanarArm::tapered(7, 3.0, 0.8, 0.45, 0.9, 1.0)
}

/// Sinusoids of `amplitude` about `offset`, a different frequency per joint.
pub fn joint_sinusoids(n: usize, amplitude: f64, offset: f64) -> Sinusoids {
    Sinusoids {
        offsets: vec![offset; n],
        amplitudes: vec![amplitude; n],
        frequencies: (0..n).map(|i| 0.6 + 0.15 * i as f64).collect(),
        phases: (0..n).map(|i| 0.4 * i as f64).collect(),
    }
}

/// The torque that makes `q'' = q_d''(0)` at the start, so that a run from
/// `q = q_d(0)`, `q' = q_d'(0)` starts with `e = e' = e'' = 0`.
pub fn exact_initial_torque(
    plant: &dyn Plant,
    r0: &ftc_sim::reference::ReferenceSample,
) -> Vec<f64> {
    plant
        .inverse_dynamics(0.0, &r0.q, &r0.qdot, &r0.qddot)
        .as_slice()
        .to_vec()
}

/// An FMU for `dof` joints in a temporary folder, removed on drop.
pub struct PackagedFmu {
    _folder: tempfile::TempDir,
    pub path: std::path::PathBuf,
}

pub fn package(dof: usize) -> PackagedFmu {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("FiniteTimeController.fmu");
    ftc_packaging::write_fmu(dof, &path).unwrap();
    PackagedFmu {
        _folder: folder,
        path,
    }
}

/// Runs `tests/python/<script>` with `args` under `$PYTHON` (default
/// `python3`): success, standard output, standard error.
pub fn python(script: &str, args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    python_in(&python, script, args)
}

/// The same, in cofmpy's virtual environment (`tests/install.sh`).
pub fn cofmpy_python(script: &str, args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let python = std::env::var("COFMPY_PYTHON").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/target/cofmpy/bin/python").into()
    });
    python_in(&python, script, args)
}

fn python_in(python: &str, script: &str, args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/python")
        .join(script);
    let output = std::process::Command::new(python)
        .arg(&path)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// The arm of `examples/urdf` named `robot`, its nominal model packaged in
/// the controller FMU, as `scenario.py` prints it: its last table is
/// `[controller]`.
pub fn urdf_arm(robot: &str) -> String {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/urdf/scenario.py");
    let output = std::process::Command::new("python3")
        .arg(&script)
        .arg(robot)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{} (pip install -r tests/python/requirements.txt): {}",
        script.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

/// One step of a 2-joint `controller` at `t` with `[q, q', q'']` measured and
/// the nominal inertia `m_hat`, tracking `(0.5 sin t, 0.4 sin 1.5t)`; the
/// reference's position at `t`.
pub fn step_on_two_sines(
    controller: &mut Controller,
    t: f64,
    [q, qdot, qddot]: [&[f64; 2]; 3],
    m_hat: &[f64],
    h: f64,
) -> [f64; 2] {
    let reference = |d: usize| -> [f64; 2] {
        let at = |w: f64, a: f64| {
            a * w.powi(d as i32) * (w * t + d as f64 * std::f64::consts::FRAC_PI_2).sin()
        };
        [at(1.0, 0.5), at(1.5, 0.4)]
    };
    controller
        .step(
            &ftc_law::Measurement {
                t,
                q,
                qdot,
                qddot,
                qddot_estimate: None,
                q_d: &reference(0),
                q_d_dot: &reference(1),
                q_d_ddot: &reference(2),
                q_d_dddot: &reference(3),
                f_hat: &[0.0, 0.0],
                m_hat: Some(m_hat),
                torque_ramped: false,
            },
            h,
        )
        .unwrap();
    reference(0)
}

/// The reference scenario's settings for an `n`-joint arm starting at rest at
/// `q0`, with zero torque.
pub fn config_for(n: usize, q0: Vec<f64>, duration: f64, hold: Hold) -> SimConfig {
    SimConfig {
        duration,
        q0,
        qdot0: vec![0.0; n],
        v0: vec![0.0; n],
        hold,
        ..SimConfig::section7(hold)
    }
}

/// A scenario made in code: a planar arm following sinusoids, with the
/// acceleration's source and timing inferred, as a scenario file has them.
pub fn planar_scenario(
    arm: PlanarArm,
    reference: Sinusoids,
    config: ftc_sim::SimConfig,
    parameters: Parameters,
) -> finite_time_controller::scenario::Scenario {
    use finite_time_controller::scenario::{Arm, Master, QddotConnection, Scenario};
    use ftc_sim::reference::Trajectory;
    Scenario {
        name: "planar".into(),
        arm_definition: ftc_sim::arm::ArmDefinition::Planar(arm.clone()),
        arm: Arm::Planar(arm),
        master: Master::Jacobi,
        qddot: QddotConnection::Connected,
        pair_hold: ftc_sim::Hold::ZeroOrder,
        nominal: None,
        nominal_chain: None,
        trajectory: Trajectory::Sines(reference),
        config,
        parameters: Parameters {
            acceleration_timing: ftc_law::AccelerationTiming::Inferred,
            estimation: ftc_law::Estimation {
                acceleration: ftc_law::AccelerationSource::Inferred,
                ..parameters.estimation
            },
            ..parameters
        },
        baselines: Default::default(),
    }
}

/// An instance of `fmu` set up at t = 0 and through initialization, with its
/// start values.
pub fn initialized<'f>(fmu: &'f ftc_master::Fmu) -> ftc_master::Slave<'f> {
    let slave = fmu.instantiate("under test", false).unwrap();
    slave.setup_experiment(0.0, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    slave
}

/// The start value of the Integer variable `name` of a fresh instance of
/// `fmu`, read in initialization mode.
pub fn integer_start(fmu: &ftc_master::Fmu, name: &str) -> i32 {
    let slave = fmu.instantiate("start values", false).unwrap();
    slave.setup_experiment(0.0, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    let mut value = [0];
    slave
        .get_integer(&[fmu.value_reference(name).unwrap()], &mut value)
        .unwrap();
    value[0]
}

/// The messages of a call that must be refused.
pub fn refusal(result: Result<ftc_fmi2::Status, ftc_master::CallError>) -> String {
    result
        .expect_err("the call should be refused")
        .messages
        .join("; ")
}

/// Each call refused with a message that contains its expected text.
pub fn assert_refused(cases: Vec<(Result<ftc_fmi2::Status, ftc_master::CallError>, &str)>) {
    for (result, expected) in cases {
        let message = refusal(result);
        assert!(
            message.contains(expected),
            "expected '{expected}' in: {message}"
        );
    }
}

/// Serialized FMU state `bytes` with byte `at` flipped: refused for its checksum.
pub fn assert_corrupted_state_refused(slave: &ftc_master::Slave, bytes: &[u8], at: usize) {
    let mut corrupted = bytes.to_vec();
    corrupted[at] ^= 0xff;
    let message = slave
        .deserialize_state(&corrupted)
        .err()
        .expect("corrupted state bytes should be refused")
        .messages
        .join("; ");
    assert!(message.contains("checksum mismatch"), "{message}");
}

/// The torques of a CSV written by a Python master (one row per line: the
/// time, then `v[1..n]`), without the time.
pub fn torque_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|line| {
            line.split(',')
                .skip(1)
                .map(|x| x.parse().unwrap())
                .collect()
        })
        .collect()
}

/// The largest difference between two runs' torques, step by step.
pub fn largest_difference<A: AsRef<[f64]>, B: AsRef<[f64]>>(a: &[A], b: &[B]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            x.as_ref()
                .iter()
                .zip(y.as_ref())
                .map(|(p, q)| (p - q).abs())
        })
        .fold(0.0, f64::max)
}

/// The largest difference between two traces' torques.
pub fn torque_difference(a: &ftc_sim::Trace, b: &ftc_sim::Trace) -> f64 {
    let torques = |t: &ftc_sim::Trace| -> Vec<Vec<f64>> {
        t.samples.iter().map(|s| s.v().to_vec()).collect()
    };
    largest_difference(&torques(a), &torques(b))
}

/// A CSV file of numbers under a header line: the column names and the rows.
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|line| line.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The number a script printed after `label` on a line of `stdout`.
pub fn printed_figure(stdout: &str, label: &str) -> f64 {
    stdout
        .lines()
        .find_map(|line| line.strip_prefix(label))
        .unwrap_or_else(|| panic!("no '{label}' in {stdout}"))
        .trim()
        .parse()
        .unwrap_or_else(|e| panic!("'{label}' in {stdout}: {e}"))
}

/// Asserts that `figure` is within `factor` times of the `quoted` one, either way.
pub fn assert_within(figure: f64, quoted: f64, factor: f64, what: &str) {
    println!("{what}: {figure:.3e} (quoted {quoted:.3e})");
    assert!(
        figure <= factor * quoted && figure >= quoted / factor,
        "{what}: {figure:e}, quoted {quoted:e} (within {factor} times)"
    );
}

/// The Rust master driving `fmu` with the open-loop signal at `signal` (a
/// CSV of `t` and inputs by name, at a fixed step): at each row but the last
/// the inputs set, one step, the torques `v[1..n]` read: one row per step.
pub fn open_loop_torques(fmu: &ftc_master::Fmu, signal: &std::path::Path) -> Vec<Vec<f64>> {
    let (header, rows) = read_csv(signal);
    let slave = fmu.instantiate("open loop", false).unwrap();
    slave.setup_experiment(0.0, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    let names: Vec<&str> = header[1..].iter().map(String::as_str).collect();
    let inputs = fmu.value_references(&names).unwrap();
    let n = names.iter().filter(|name| name.starts_with("q[")).count();
    let torque_names: Vec<String> = (1..=n).map(|i| format!("v[{i}]")).collect();
    let torque_names: Vec<&str> = torque_names.iter().map(String::as_str).collect();
    let torques = fmu.value_references(&torque_names).unwrap();
    let h = rows[1][0] - rows[0][0];
    let mut out = Vec::with_capacity(rows.len());
    for row in &rows[..rows.len() - 1] {
        slave.set_real(&inputs, &row[1..]).unwrap();
        slave.do_step(row[0], h).unwrap();
        let mut v = vec![0.0; n];
        slave.get_real(&torques, &mut v).unwrap();
        out.push(v);
    }
    out
}

/// The rows of a table whose first column is the time, without it.
pub fn without_time(rows: &[Vec<f64>]) -> Vec<&[f64]> {
    rows.iter().map(|row| &row[1..]).collect()
}
