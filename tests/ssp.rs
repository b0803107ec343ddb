//! The scenario as an SSP file (`package --system`): the controller, arm and
//! trajectory FMUs with their connections and parameter set, run by the Rust
//! master and by fmpy's SSP runner; and the refusals of files a master cannot run.

mod common;

use common::{largest_difference, python, torque_difference, torque_rows};
use finite_time_controller::cosimulation::{
    through_pair, through_ssp, through_ssp_from, write_system, Start,
};
use finite_time_controller::scenario::Scenario;
use ftc_law::AccelerationTiming;
use ftc_master::ssp::{SspFile, SystemStructure};
use ftc_master::{Coupling, Fmu};
use ftc_sim::reference::Reference;
use ftc_sim::Trace;
use std::path::{Path, PathBuf};

fn section7() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/two_link_sines.json");
    Scenario::load(&path).unwrap()
}

/// The section 7 scenario's SSP file in a fresh folder.
fn section7_file() -> (tempfile::TempDir, PathBuf) {
    let folder = tempfile::tempdir().unwrap();
    let path = system_file(&section7(), folder.path());
    (folder, path)
}

/// Runs a script of `tests/python` and returns what it printed; a failure
/// fails the test with both of its outputs.
fn script(name: &str, args: &[&std::ffi::OsStr]) -> String {
    let (ok, stdout, stderr) = python(name, args);
    assert!(ok, "{name}: {stdout}\n{stderr}");
    stdout
}

fn system_file(scenario: &Scenario, folder: &Path) -> PathBuf {
    let path = folder.join("system.ssp");
    write_system(scenario, Path::new("."), &path).unwrap();
    path
}

#[test]
fn the_rust_master_runs_the_file_as_it_runs_the_pair() {
    let scenario = section7();
    let folder = tempfile::tempdir().unwrap();
    let path = system_file(&scenario, folder.path());
    let from_file = through_ssp(&path, Coupling::Jacobi, 1e-3).unwrap();

    let ssp = SspFile::open(&path).unwrap();
    let fmus = ssp.load_fmus().unwrap();
    let parameters = ftc_law::Parameters {
        acceleration_timing: AccelerationTiming::PreviousTorque,
        ..scenario.parameters.clone()
    };
    let pair = through_pair(
        &fmus[0],
        &fmus[1],
        &scenario,
        &parameters,
        Coupling::Jacobi,
        &mut |_| {},
    )
    .unwrap();
    let difference = torque_difference(&from_file, &pair);
    // The trajectory FMU samples at point + step, the signal source at (k + 1) h.
    assert!(difference <= 1e-10, "{difference:e} N m");
    let late = from_file.max_error_after(3.0);
    println!("SSP file, Rust master, Jacobi: ||e|| on [3, 6] s {late:e}");
    assert!(late <= 2e-5, "{late:e}");
    assert!(from_file.summary().max_torque_step <= 0.3);
}

#[test]
fn a_gauss_seidel_scenario_writes_a_file_for_gauss_seidel_masters() {
    let mut scenario = section7();
    scenario.master = finite_time_controller::scenario::Master::GaussSeidel;
    let folder = tempfile::tempdir().unwrap();
    let path = system_file(&scenario, folder.path());
    let timing = SspFile::open(&path)
        .unwrap()
        .structure
        .parameters
        .iter()
        .find(|p| p.at.variable == "acceleration_timing")
        .map(|p| p.value);
    // The file is the same for every master: the FMU infers the timing.
    assert_eq!(timing, Some(ftc_master::ssp::ParameterValue::Integer(2)));
    let trace = through_ssp(&path, Coupling::GaussSeidel, 1e-3).unwrap();
    let late = trace.max_error_after(3.0);
    println!("SSP file, Rust master, Gauss-Seidel: ||e|| on [3, 6] s {late:e}");
    assert!(late <= 2e-5, "{late:e}");
}

/// fmpy validates the schema and every FMU, and its SSP runner (Jacobi, its
/// connections starting at 0) keeps the loop within the Rust master's
/// bounds, with the acceleration measured and estimated from `qdot`.
#[test]
fn fmpy_runs_the_file_with_its_ssp_runner() {
    for (source, bound) in [
        (ftc_law::AccelerationSource::Input, 2e-5),
        (ftc_law::AccelerationSource::StepMeans, 5e-5),
    ] {
        let mut scenario = section7();
        scenario.parameters.estimation.acceleration = source;
        let folder = tempfile::tempdir().unwrap();
        let path = system_file(&scenario, folder.path());
        let (ok, stdout, stderr) = python("fmpy_ssp.py", &[path.as_os_str()]);
        println!("{source:?}:\n{stdout}");
        assert!(ok, "{stdout}\n{stderr}");
        for component in ["controller", "arm", "trajectory"] {
            assert!(
                stdout.contains(&format!("fmpy.validate_fmu ({component}): no problems")),
                "{stdout}"
            );
        }
        let figure = |label: &str| common::printed_figure(&stdout, label);
        let late = figure("largest ||e|| on [3, 6] s:");
        assert!(late <= bound, "{source:?}: {late:e}");
        assert!(figure("largest torque step:") <= 1.0);
        assert!(
            !stdout.contains("WARNING") && !stderr.contains("WARNING"),
            "no divergence warning expected: {stdout}{stderr}"
        );
    }
}

/// The 7-joint arm of the tests, sines about its start, as a scenario.
fn seven_joint() -> Scenario {
    let arm = common::seven_link_arm();
    let (mut base, _) = common::parameters_for(&arm, 6.0);
    base.jump_estimate = ftc_law::JumpEstimate::Identified;
    let reference = common::joint_sinusoids(7, 0.3, 0.2);
    let q0: Vec<f64> = reference.sample(0.0).q.iter().map(|q| q + 0.1).collect();
    let config = common::config_for(7, q0, 6.0, ftc_sim::Hold::ZeroOrder);
    common::planar_scenario(arm, reference, config, base)
}

/// The arm of `examples/urdf` named `robot` as the manual's walk-through
/// makes it: `examples/urdf/scenario.py`.
fn urdf_scenario(robot: &str) -> Scenario {
    let text = common::urdf_arm(robot);
    Scenario::parse(&text, "toml", Path::new(&format!("{robot}.toml"))).unwrap()
}

/// The 7-joint arm as an SSP file: fmpy's SSP runner tracks it to the Rust
/// master's figure.
#[test]
fn fmpy_runs_a_seven_joint_file() {
    let folder = tempfile::tempdir().unwrap();
    let path = system_file(&seven_joint(), folder.path());
    let (ok, stdout, stderr) = python("fmpy_ssp.py", &[path.as_os_str()]);
    println!("{stdout}");
    assert!(ok, "{stdout}\n{stderr}");
    let figure = |label: &str| common::printed_figure(&stdout, label);
    common::assert_within(
        figure("largest ||e|| on [3, 6] s:"),
        6.07e-5,
        1.5,
        "the 7-joint arm in fmpy's SSP runner",
    );
    // Its first inputs are zeros; the law starts over at the next point.
    assert!(figure("largest torque step:") <= 0.6);
}

/// Runs the SSP file at `path` in OMSimulator (`mode` "cli" or "api") to
/// its stop time at its step: what it printed, with nothing OMSimulator
/// logged as a warning or an error, and its torques after each step.
fn omsimulator(mode: &str, path: &Path, folder: &Path) -> (String, Vec<Vec<f64>>) {
    let structure = SspFile::open(path).unwrap().structure;
    let torques = folder.join(format!("omsimulator_{mode}.csv"));
    let (stop, step) = (
        structure.stop_time.to_string(),
        structure.step_size.unwrap().to_string(),
    );
    let (ok, stdout, stderr) = python(
        "omsimulator_ssp.py",
        &[
            mode.as_ref(),
            path.as_os_str(),
            torques.as_os_str(),
            stop.as_ref(),
            step.as_ref(),
        ],
    );
    assert!(ok, "OMSimulator ({mode}): {stdout}\n{stderr}");
    for line in stdout.lines().chain(stderr.lines()) {
        assert!(
            !line.starts_with("warning:") && !line.starts_with("error:"),
            "OMSimulator ({mode}) logged: {line}"
        );
    }
    (stdout, torque_rows(&torques))
}

/// OMSimulator's command line on the files of the 2-DOF arm, the 7-joint arm
/// and the Panda as `package --system` writes them: imported with nothing
/// logged, the torques of the Rust master stepping the same file in
/// OMSimulator's order (to the 12 digits of its result file), and the figure
/// within 2x of the Rust master's under Jacobi order, without being told
/// which order it is in.
#[test]
fn omsimulator_runs_the_files_as_written() {
    // What the manual's table quotes for each file.
    for (name, scenario, quoted) in [
        ("2-DOF", section7(), 1.42e-5),
        ("7-joint", seven_joint(), 6.06e-5),
        ("Panda", urdf_scenario("panda"), 5.22e-6),
    ] {
        let folder = tempfile::tempdir().unwrap();
        let path = system_file(&scenario, folder.path());
        let (stdout, torques) = omsimulator("cli", &path, folder.path());
        let ordered = through_ssp(&path, Coupling::DependencyOrder, 1e-3).unwrap();
        let rust: Vec<&[f64]> = ordered.samples[1..].iter().map(|s| s.v()).collect();
        let scale = rust
            .iter()
            .flat_map(|v| v.iter())
            .fold(1.0f64, |m, x| m.max(x.abs()));
        let difference = largest_difference(&torques, &rust);
        let figure = common::printed_figure(&stdout, "largest ||e|| on [3, 6] s:");
        let jacobi = through_ssp(&path, Coupling::Jacobi, 1e-3)
            .unwrap()
            .max_error_after(3.0);
        println!(
            "{name}: OMSimulator {figure:.3e}, Rust master Jacobi {jacobi:.3e}; torques against the Rust master in dependency order {difference:.1e} N m (largest {scale:.1} N m)"
        );
        assert!(difference <= 1e-10 * scale, "{name}: {difference:e} N m");
        common::assert_within(
            figure,
            jacobi,
            2.0,
            &format!("{name}, against the Jacobi pair"),
        );
        common::assert_within(figure, quoted, 1.5, name);
        assert!(
            common::printed_figure(&stdout, "largest torque step:") <= 1.0,
            "{name}: {stdout}"
        );
    }
}

/// OMSimulator's Python API (`SSP(path).instantiate()`, as its user would
/// script it) runs the 2-DOF file as its command line does, bit for bit in
/// the result file.
#[test]
fn omsimulator_s_python_api_runs_the_file_as_its_command_line() {
    let (folder, path) = section7_file();
    let (_, cli) = omsimulator("cli", &path, folder.path());
    let (stdout, api) = omsimulator("api", &path, folder.path());
    println!("{stdout}");
    assert_eq!(cli, api);
}

/// Reads `ssd`, with `ssv` as the text of any parameter file it names.
fn parse(ssd: &str, ssv: Option<&str>) -> Result<SystemStructure, String> {
    SystemStructure::parse(ssd, &mut |source| {
        ssv.map(str::to_owned)
            .ok_or_else(|| format!("no {source} here"))
    })
}

/// The controller's inline parameter set of `structure`, moved into an
/// `.ssv` file bound to the system, with qualified names (as OMSimulator
/// writes it).
fn with_system_parameter_file(structure: &SystemStructure) -> (String, String) {
    let ssd = structure.to_ssd();
    let start = ssd.find("        <ssd:ParameterBindings>").unwrap();
    let end = ssd.find("</ssd:ParameterBindings>\n").unwrap() + "</ssd:ParameterBindings>\n".len();
    let inline = &ssd[start..end];
    let parameters: String = inline
        .lines()
        .filter(|line| line.contains("<ssv:Parameter "))
        .map(|line| line.replace("name=\"", "name=\"controller."))
        .collect::<Vec<_>>()
        .join("\n");
    let ssv = format!(
        "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"p\"><ssv:Parameters>\n{parameters}\n</ssv:Parameters></ssv:ParameterSet>"
    );
    let ssd = ssd.replace(inline, "").replace(
        "<ssd:Elements>",
        "<ssd:ParameterBindings><ssd:ParameterBinding source=\"resources/p.ssv\"/></ssd:ParameterBindings><ssd:Elements>",
    );
    (ssd, ssv)
}

fn written_structure() -> SystemStructure {
    let scenario = section7();
    finite_time_controller::cosimulation::system_structure(
        &scenario,
        "two_link_sines",
        &scenario.parameters,
    )
}

#[test]
fn system_names_are_identifiers() {
    use ftc_master::ssp::identifier;
    assert_eq!(identifier("two_link sines.v2"), "two_link_sines_v2");
    assert_eq!(identifier("7-joint arm"), "_7_joint_arm");
    assert_eq!(identifier("--"), "system");
}

#[test]
fn the_structure_reads_back_as_written_and_from_a_parameter_file() {
    let structure = written_structure();
    assert_eq!(parse(&structure.to_ssd(), None).unwrap(), structure);
    let (ssd, ssv) = with_system_parameter_file(&structure);
    assert_eq!(parse(&ssd, Some(&ssv)).unwrap(), structure);
}

#[test]
fn files_a_master_cannot_run_are_refused_with_what_is_wrong() {
    let structure = written_structure();
    let ssd = structure.to_ssd();
    let cases = [
        (
            ssd.replace("startElement=\"arm\" startConnector=\"q[1]\"", "startElement=\"robot\" startConnector=\"q[1]\""),
            "robot.q[1]: the system has no component robot (it has controller, arm, trajectory)",
        ),
        (
            ssd.replace("<ssd:Component name=\"trajectory\"", "<ssd:Component name=\"arm\""),
            "component arm is named twice",
        ),
        (
            ssd.replace("<ssd:Elements>", "<ssd:Elements><ssd:System name=\"inner\"/>"),
            "a nested System",
        ),
        (
            ssd.replace(
                "<ssd:Component name=\"arm\" type=\"application/x-fmu-sharedlibrary\"",
                "<ssd:Component name=\"arm\" type=\"application/x-ssp-definition\"",
            ),
            "component arm: type application/x-ssp-definition; only FMUs are read",
        ),
        (
            ssd.replace("</ssd:Connections>", "<ssd:Connection startElement=\"arm\" startConnector=\"q[1]\" endElement=\"controller\" endConnector=\"q[2]\"><ssd:LinearTransformation factor=\"2\"/></ssd:Connection></ssd:Connections>"),
            "LinearTransformation is not read",
        ),
        (
            ssd.replace("<ssv:Real value=\"125.0\"/>", "<ssv:Real value=\"fast\"/>"),
            "controller.k1 = fast: expected a number",
        ),
        (
            ssd.replace("<ssv:Integer value=\"7\"/>", "<ssv:Boolean value=\"true\"/>"),
            "parameter a: Boolean values are not read",
        ),
    ];
    for (text, expected) in cases {
        let error = parse(&text, None).unwrap_err();
        assert!(
            error.contains(expected),
            "expected '{expected}' in: {error}"
        );
    }
    let (ssd, ssv) = with_system_parameter_file(&structure);
    let error = parse(&ssd, Some(&ssv.replace("controller.k1", "k1"))).unwrap_err();
    assert!(
        error.contains("parameter k1: expected component.variable"),
        "{error}"
    );
    let error = parse(&ssd, None).unwrap_err();
    assert!(error.contains("no resources/p.ssv here"), "{error}");
}

/// A file whose connections or parameters name variables the FMUs lack: the
/// master refuses it when it couples the FMUs, naming the variable.
#[test]
fn unknown_variables_are_refused_when_the_fmus_are_coupled() {
    let scenario = section7();
    let folder = tempfile::tempdir().unwrap();
    let path = system_file(&scenario, folder.path());
    let ssp = SspFile::open(&path).unwrap();
    let fmus: Vec<Fmu> = ssp.load_fmus().unwrap();
    let mut wrong = SspFile::open(&path).unwrap();
    wrong.structure.connections[0].to.variable = "position[1]".into();
    let error = wrong.system(&fmus, Coupling::Jacobi).err().unwrap();
    assert!(
        error.contains("component controller has no variable position[1]"),
        "{error}"
    );
    let mut wrong = SspFile::open(&path).unwrap();
    wrong.structure.parameters[0].at.variable = "gain".into();
    let error = wrong.system(&fmus, Coupling::Jacobi).err().unwrap();
    assert!(
        error.contains("parameter controller.gain: the FMU has no variable gain"),
        "{error}"
    );
    drop(ssp);
}

/// The torques after each step of fmpy's hand-written Jacobi loop
/// (`fmpy_pair.py`) on the controller and arm FMUs of the SSP file at
/// `path`, written into `folder`; `extra` are the script's options.
fn fmpy_loop_torques(path: &Path, folder: &Path, extra: &[&str]) -> Vec<Vec<f64>> {
    let ssp = SspFile::open(path).unwrap();
    let fmu_files = ssp.fmu_paths();
    let torques = folder.join("fmpy.csv");
    let mut args = vec![
        fmu_files[0].as_os_str(),
        fmu_files[1].as_os_str(),
        torques.as_os_str(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    script("fmpy_pair.py", &args);
    torque_rows(&torques).split_off(1)
}

/// Asserts that `torques` (written by `master`, one row after each step of a
/// run of the SSP file at `path`) are the Rust master's (`rust`, the same
/// file under Jacobi order) to `to_rust` N m, and those of fmpy's
/// hand-written Jacobi loop on its FMUs to 2e-11 N m.
fn assert_rust_and_fmpy_torques(
    master: &str,
    torques: &Path,
    (rust, to_rust): (&Trace, f64),
    path: &Path,
    folder: &Path,
) {
    let torques = torque_rows(torques);
    let rust: Vec<&[f64]> = rust.samples[1..].iter().map(|s| s.v()).collect();
    let fmpy = fmpy_loop_torques(path, folder, &[]);
    let (against_rust, against_fmpy) = (
        largest_difference(&torques, &rust),
        largest_difference(&torques, &fmpy),
    );
    println!(
        "largest torque difference, {master} against the Rust master {against_rust:e} N m, against fmpy {against_fmpy:e} N m"
    );
    assert!(against_rust <= to_rust, "{master}: {against_rust:e} N m");
    assert!(against_fmpy <= 2e-11, "{master}: {against_fmpy:e} N m");
}

/// libcosim loads the file itself (components, connections, the parameter
/// bindings) and steps it in its fixed-step algorithm: the torques are the
/// Rust master's, and those of fmpy driving the same controller and arm
/// FMUs in a hand-written Jacobi loop.
#[test]
fn libcosim_runs_the_file_as_the_rust_master_and_fmpy_do() {
    let (folder, path) = section7_file();
    let torques = folder.path().join("torques.csv");
    let rust = through_ssp(&path, Coupling::Jacobi, 1e-3).unwrap();
    let steps = (rust.samples.len() - 1).to_string();
    let stdout = script(
        "libcosim_ssp.py",
        &[path.as_os_str(), torques.as_os_str(), steps.as_ref()],
    );
    println!("{stdout}");
    assert!(
        stdout.contains("acceleration_timing = 2"),
        "the binding should be applied: {stdout}"
    );
    // libcosim's nanosecond time grid moves the last bits.
    assert_rust_and_fmpy_torques("libcosim", &torques, (&rust, 2e-11), &path, folder.path());
}

/// The file's three FMUs made into one FMU container (fmu-manipulation-toolbox:
/// the connections as internal links, the bindings as start values), run by
/// fmpy: the closed loop inside the container gives the Rust master's
/// torques, and fmpy's in a hand-written Jacobi loop on the same FMUs.
#[test]
fn an_fmu_container_of_the_files_fmus_runs_the_loop_as_the_rust_master_does() {
    let (folder, path) = section7_file();
    let torques = folder.path().join("container.csv");
    let stdout = script(
        "container_loop.py",
        &[path.as_os_str(), torques.as_os_str()],
    );
    println!("{stdout}");
    let rust = through_ssp(&path, Coupling::Jacobi, 1e-3).unwrap();
    assert_rust_and_fmpy_torques(
        "the container",
        &torques,
        (&rust, 0.0),
        &path,
        folder.path(),
    );
    let late: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("largest ||e|| on [3, 6] s: "))
        .and_then(|x| x.parse().ok())
        .unwrap();
    // Printed to 7 digits.
    let expected = rust.max_error_after(3.0);
    assert!(
        (late - expected).abs() <= 1e-6 * expected,
        "the container's ||e|| on [3, 6] s: {late:e}, the Rust master's {expected:e}"
    );
}

/// fmpy's SSP runner drives the file's FMUs as a hand-written fmpy Jacobi
/// loop that, like the runner, starts every connection at 0: the same
/// torques. (Its torques are not the other masters', which start from the
/// FMUs' initial outputs.)
#[test]
fn fmpy_s_ssp_runner_gives_the_torques_of_an_fmpy_loop_started_at_zero() {
    let (folder, path) = section7_file();
    let runner_torques = folder.path().join("runner.csv");
    script(
        "fmpy_ssp.py",
        &[path.as_os_str(), runner_torques.as_os_str()],
    );
    let fmpy = fmpy_loop_torques(&path, folder.path(), &["--zero-start"]);
    let difference = largest_difference(&torque_rows(&runner_torques), &fmpy);
    println!("largest torque difference, fmpy's SSP runner against an fmpy loop started at 0: {difference:e} N m");
    assert!(difference <= 1.5e-10, "{difference:e} N m");
}

/// A Jacobi loop that reads every output before it sets any input hands the
/// controller, at the start, the arm's acceleration under the arm's own
/// start torque (0) rather than under the controller's starting torque. The
/// Panda's first torque change must not be read as a Gauss-Seidel master's:
/// under the predictive rule and the mean to hold that verdict lost the arm
/// at 0.088 s.
#[test]
fn a_loop_that_reads_the_arm_before_it_sets_its_torque_keeps_the_panda() {
    let folder = tempfile::tempdir().unwrap();
    let path = system_file(&urdf_scenario("panda"), folder.path());
    let exchanged = through_ssp(&path, Coupling::Jacobi, 1e-3).unwrap();
    let as_initialized = through_ssp_from(&path, Coupling::Jacobi, 1e-3, Start::AsInitialized)
        .unwrap_or_else(|e| panic!("the loop must keep the arm: {e}"));
    let (late, quoted) = (
        as_initialized.max_error_after(3.0),
        exchanged.max_error_after(3.0),
    );
    println!("max ||e|| on [3, 6] s: {late:e}, the start exchanged: {quoted:e}");
    common::assert_within(late, quoted, 1.5, "the Panda, the start not exchanged");
}

/// cofmpy couples the file's FMUs with its default master: Jacobi within the
/// loop of arm and controller, but the trajectory FMU, which feeds that loop,
/// stepped before it, so that the controller stepping from `t` is handed
/// `q_d(t + h)`. Against that reference the loop tracks as under the Rust
/// master; against `q_d(t)` the one-step lead is what remains. Its first
/// step sees every connection at 0 and the arm's under no torque; the
/// controller starts over at the next point (on the 7-joint arm the torque
/// stepped by 13.7 N m at the start, and by more than 1 N m for 50 ms,
/// before it did), and its watch does not take the UR5's settling in the
/// first steps for a torque that chatters.
#[test]
fn cofmpy_couples_the_file_s_fmus() {
    // cofmpy sets no Integer parameter, so the 7-joint arm is the docs' file,
    // every choice at its default.
    let seven_joint =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("figures/scenarios/seven_link.toml");
    for (arm, scenario, step_bound) in [
        ("2-DOF", section7(), 0.5),
        ("7-joint", Scenario::load(&seven_joint).unwrap(), 2.0),
        ("UR5", urdf_scenario("ur5"), 8.0),
    ] {
        let folder = tempfile::tempdir().unwrap();
        let path = system_file(&scenario, folder.path());
        let rust = through_ssp(&path, Coupling::Jacobi, 1e-3)
            .unwrap()
            .max_error_after(3.0);
        let (ok, stdout, stderr) = common::cofmpy_python("cofmpy_ssp.py", &[path.as_os_str()]);
        println!("{arm}:\n{stdout}");
        assert!(ok, "{stdout}\n{stderr}");
        assert!(
            stdout.contains("cofmpy's order: [['trajectory'], "),
            "{stdout}"
        );
        let figure = |label: &str| common::printed_figure(&stdout, label);
        let ahead = figure("largest ||q(t) - q_d(t + h)|| on [3, 6] s:");
        common::assert_within(ahead, rust, 1.5, arm);
        let late = figure("largest ||e|| on [3, 6] s:");
        assert!(late > 5.0 * ahead && late < 1e-3, "{arm}: {late:e}");
        let step = figure("largest torque step:");
        assert!(step <= step_bound, "{arm}: {step}");
        assert!(!stdout.contains("WARNING"), "{stdout}");
    }
}

/// A scenario whose arm reports no acceleration writes a file without the
/// `qddot` connections, and the controller in it goes on from `qdot` as in
/// the pair (README.md: 9.09e-6 on [3, 6] s under the Jacobi master).
#[test]
fn a_scenario_without_qddot_writes_a_file_without_it() {
    let mut scenario = section7();
    scenario.qddot = finite_time_controller::scenario::QddotConnection::NotConnected;
    let folder = tempfile::tempdir().unwrap();
    let path = system_file(&scenario, folder.path());
    let structure = SspFile::open(&path).unwrap().structure;
    assert!(
        structure
            .connections
            .iter()
            .all(|c| !c.from.variable.starts_with("qddot")),
        "{:?}",
        structure.connections
    );
    assert_eq!(structure.connections.len(), 2 * 3 + 2 * 4);
    let late = through_ssp(&path, Coupling::Jacobi, 1e-3)
        .unwrap()
        .max_error_after(3.0);
    common::assert_within(late, 9.09e-6, 1.5, "the 2-DOF file without qddot");
}
