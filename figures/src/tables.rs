//! The figure tables, by name: each runs its scenarios and writes its
//! Markdown table.

use crate::runs::{cofmpy_ssp, fmpy_ssp, rust_ssp, simulated, Base, Figures};
use finite_time_controller::demo;
use ftc_master::Coupling;

/// What builds a table: its Markdown, or why it could not be built.
type Builder = fn() -> Result<String, String>;

/// The tables a doc may mark, by name, each with the function that builds it.
const TABLES: &[(&str, Builder)] = &[
    ("main-job", main_job),
    ("compare-three-link", compare_three_link),
    ("coupling", coupling),
    ("coupling-inferred", coupling_inferred),
    ("coupling-first-order", coupling_first_order),
    ("coupling-held-start", coupling_held_start),
    ("acceleration-timing", acceleration_timing),
    ("jump-estimate", jump_estimate),
    ("pair", pair),
    ("urdf", urdf),
    ("estimation", estimation),
    ("estimation-noise", estimation_noise),
    ("acceleration-source", acceleration_source),
    ("ssp", ssp),
    ("cofmpy", cofmpy),
];

/// The names a doc may mark a table with.
pub fn names() -> impl Iterator<Item = &'static str> {
    TABLES.iter().map(|(name, _)| *name)
}

const TWO_LINK: Base = Base::File("examples/scenarios/two_link_sines.json");
const THREE_LINK: Base = Base::File("examples/scenarios/three_link.toml");
/// The same arm and reference, every choice at its default.
const THREE_LINK_DEFAULTS: Base = Base::FileWith(
    "examples/scenarios/three_link.toml",
    "hold = \"zero-order\"\n[controller]\ndiscretization = \"inferred\"\n",
);
const SEVEN_LINK: Base = Base::File("figures/scenarios/seven_link.toml");
const PANDA: Base = Base::Urdf("panda");
const UR5: Base = Base::Urdf("ur5");

const JACOBI: &str = "[cosimulation]\nmaster = \"jacobi\"\n";
const GAUSS_SEIDEL: &str = "[cosimulation]\nmaster = \"gauss-seidel\"\n";
const DEPENDENCY_ORDER: &str = "[cosimulation]\nmaster = \"dependency-order\"\n";
const NOT_CONNECTED: &str = "qddot = \"not-connected\"\n";
const FIRST_ORDER: &str = "hold = \"first-order\"\n";

/// The table `name`.
pub fn build(name: &str) -> Result<String, String> {
    let (_, build) = TABLES
        .iter()
        .find(|(known, _)| *known == name)
        .ok_or_else(|| format!("no table is named {name:?}"))?;
    build()
}

fn markdown(header: &[&str], rows: Vec<Vec<String>>) -> String {
    let mut out = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for row in rows {
        out += &format!("| {} |\n", row.join(" | "));
    }
    out
}

/// `1.11e-5`: the precision the docs quote errors at.
fn error(x: f64) -> String {
    format!("{x:.2e}")
}

fn newton_metres(x: f64) -> String {
    format!("{x:.2} N m")
}

/// A run's outcome as a cell: `show` of its figures, or where it was lost.
fn cell(outcome: &Result<Figures, String>, show: impl Fn(&Figures) -> String) -> String {
    match outcome {
        Ok(figures) => show(figures),
        Err(message) => match message
            .split("t = ")
            .nth(1)
            .and_then(|r| r.split(':').next())
        {
            Some(t) => match t.parse::<f64>() {
                Ok(t) => format!("lost at {t:.3} s"),
                Err(_) => format!("lost at t = {t}"),
            },
            None => format!("lost ({message})"),
        },
    }
}

fn late(outcome: &Result<Figures, String>) -> String {
    cell(outcome, |f| error(f.late))
}

/// `defaults / told`, where both runs held.
fn ratio(defaults: &Result<Figures, String>, told: &Result<Figures, String>) -> String {
    match (defaults, told) {
        (Ok(d), Ok(t)) if d.late >= 0.01 * t.late => format!("{:.2}", d.late / t.late),
        (Ok(d), Ok(t)) => format!("{:.1e}", d.late / t.late),
        _ => String::new(),
    }
}

fn step(outcome: &Result<Figures, String>) -> String {
    cell(outcome, |f| newton_metres(f.step))
}

fn late_and_step(outcome: &Result<Figures, String>) -> String {
    cell(outcome, |f| {
        format!(
            "{}, largest torque step {}",
            error(f.late),
            newton_metres(f.step)
        )
    })
}

fn controller(lines: &str) -> String {
    format!("[controller]\n{lines}")
}

fn compare_three_link() -> Result<String, String> {
    finite_time_controller::cli::compare_table(&crate::runs::scenario(THREE_LINK, "")?.0)
}

fn main_job() -> Result<String, String> {
    let folder = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    let path = folder.path().join("controller.fmu");
    ftc_packaging::write_fmu(2, &path)?;
    let fmu = ftc_master::Fmu::load(&path)?;
    Ok(demo::section7_table(&demo::section7_runs(&fmu)?))
}

/// The loops a user builds, every choice at its default except where the
/// row says: the Rust master and fmpy's SSP runner on the SSP file.
fn coupling() -> Result<String, String> {
    let rows: [(&str, &str, Base, String, bool); 9] = [
        (
            "2-DOF arm",
            "Rust master, Jacobi",
            TWO_LINK,
            JACOBI.into(),
            false,
        ),
        (
            "same",
            "fmpy `simulate_ssp` on the SSP file",
            TWO_LINK,
            JACOBI.into(),
            true,
        ),
        (
            "same",
            "Rust master, Gauss-Seidel",
            TWO_LINK,
            GAUSS_SEIDEL.into(),
            false,
        ),
        (
            "same",
            "Rust master, OMSimulator's dependency order",
            TWO_LINK,
            DEPENDENCY_ORDER.into(),
            false,
        ),
        (
            "2-DOF arm, `qddot` not connected",
            "Rust master, Jacobi",
            TWO_LINK,
            format!("{JACOBI}{NOT_CONNECTED}"),
            false,
        ),
        (
            "2-DOF arm, acceleration estimated from `qdot` (`acceleration_source = 2`)",
            "fmpy `simulate_ssp` on the SSP file",
            TWO_LINK,
            format!(
                "{JACOBI}{}",
                controller("acceleration_source = \"step-means\"")
            ),
            true,
        ),
        (
            "7-joint tapered planar arm, scalar estimate",
            "Rust master, Jacobi",
            SEVEN_LINK,
            JACOBI.into(),
            false,
        ),
        (
            "Franka Panda from its URDF, nominal model 10 % off (`examples/urdf`)",
            "Rust master, Jacobi, arm FMU from the URDF",
            PANDA,
            String::new(),
            false,
        ),
        (
            "UR5 from its URDF, nominal model 15 % off",
            "same",
            UR5,
            String::new(),
            false,
        ),
    ];
    let mut table = Vec::new();
    for (arm, master, base, set, through_fmpy) in rows {
        let outcome = if through_fmpy {
            Ok(fmpy_ssp(base, &set)?)
        } else {
            simulated(base, &set)?
        };
        table.push(vec![
            arm.into(),
            master.into(),
            late(&outcome),
            step(&outcome),
        ]);
    }
    Ok(markdown(
        &["loop", "master", "`‖e‖` on [3, 6] s", "largest torque step"],
        table,
    ))
}

/// Every choice at its default against the best setting told by hand, under
/// each master of the tool, `qddot` connected and not.
fn coupling_inferred() -> Result<String, String> {
    let current = || "acceleration_timing = \"current\"".to_string();
    let previous = |jump: &str| {
        format!("acceleration_timing = \"previous-torque\"\njump_estimate = \"{jump}\"")
    };
    let scalar = |jump: &str| [previous(jump), current(), current()];
    let model = || {
        [
            ("previous-torque", "held-mean"),
            ("current", "step-mean"),
            ("current", "held-mean"),
        ]
        .map(|(timing, output)| {
            format!("acceleration_timing = \"{timing}\"\ndiscretization = \"predictive\"\ntorque_output = \"{output}\"")
        })
    };
    // Each arm with the setting told under each master, in their order.
    let arms = [
        ("2-DOF reference arm", TWO_LINK, scalar("inertia")),
        (
            "3-link arm, point to point",
            THREE_LINK_DEFAULTS,
            scalar("identified"),
        ),
        (
            "7-joint tapered planar arm",
            SEVEN_LINK,
            scalar("identified"),
        ),
        ("Franka Panda, nominal model packaged", PANDA, model()),
        ("UR5, nominal model packaged", UR5, model()),
    ];
    let masters = [
        ("Jacobi", JACOBI),
        ("Gauss-Seidel", GAUSS_SEIDEL),
        ("dependency order (OMSimulator's)", DEPENDENCY_ORDER),
    ];
    let mut table = Vec::new();
    for (arm, base, told) in &arms {
        for ((master, set), told) in masters.iter().zip(told) {
            table.push(told_row(arm, master, "connected", *base, set, told)?);
        }
    }
    for (arm, base, _) in arms {
        for (master, set) in &masters[..2] {
            let set = format!("{set}{NOT_CONNECTED}");
            table.push(told_row(
                arm,
                master,
                "not connected",
                base,
                &set,
                ESTIMATED,
            )?);
        }
    }
    Ok(told_table(table))
}

/// The setting told beside the defaults where `qddot` is not connected.
const ESTIMATED: &str = "acceleration_source = \"step-means\"\nreaching_steps = 2";

/// A row of a table of the defaults against a setting told by hand: the
/// scenario `base` with `set`, then with `setting` added.
fn told_row(
    arm: &str,
    master: &str,
    qddot: &str,
    base: Base,
    set: &str,
    setting: &str,
) -> Result<Vec<String>, String> {
    let defaults = simulated(base, set)?;
    let by_hand = simulated(base, &format!("{set}{}", controller(setting)))?;
    Ok(vec![
        arm.into(),
        master.into(),
        qddot.into(),
        late(&defaults),
        late(&by_hand),
        format!("`{}`", setting.replace('\n', "`, `")),
        ratio(&defaults, &by_hand),
        cell(&defaults, |f| newton_metres(f.settled_step)),
    ])
}

fn told_table(rows: Vec<Vec<String>>) -> String {
    markdown(
        &[
            "arm",
            "master",
            "`qddot`",
            "defaults",
            "told",
            "told setting",
            "defaults / told",
            "largest torque step after 10 ms, defaults",
        ],
        rows,
    )
}

/// The same matrix under first-order hold: the arm ramps the torque over
/// the step, under Gauss-Seidel from the torque at the step's start, under
/// the Jacobi master and dependency order from the torque handed out at it,
/// at the rate of the step before.
fn coupling_first_order() -> Result<String, String> {
    let arms = [
        ("2-DOF reference arm", TWO_LINK, false),
        ("3-link arm, point to point", THREE_LINK_DEFAULTS, false),
        ("7-joint tapered planar arm", SEVEN_LINK, false),
        ("Franka Panda, nominal model packaged", PANDA, true),
        ("UR5, nominal model packaged", UR5, true),
    ];
    // Each master's timing, and the output the predictive rule needs there.
    let masters = [
        ("Jacobi", JACOBI, "previous-torque", "held-mean"),
        ("Gauss-Seidel", GAUSS_SEIDEL, "current", "reached"),
        (
            "dependency order (OMSimulator's)",
            DEPENDENCY_ORDER,
            "current",
            "reached",
        ),
    ];
    let mut table = Vec::new();
    for (arm, base, model) in arms {
        for (qddot, more) in [("connected", ""), ("not connected", NOT_CONNECTED)] {
            for (master, set, timing, output) in masters {
                let mut told = format!("acceleration_timing = \"{timing}\"");
                if model {
                    told +=
                        &format!("\ndiscretization = \"predictive\"\ntorque_output = \"{output}\"");
                }
                let setting = if more.is_empty() {
                    told.as_str()
                } else {
                    ESTIMATED
                };
                let set = format!("{FIRST_ORDER}{set}{more}");
                table.push(told_row(arm, master, qddot, base, &set, setting)?);
            }
        }
    }
    Ok(told_table(table))
}

/// The 7-joint arm started at the torque that holds it, under every master
/// and hold, `qddot` connected and not, every choice at its default.
fn coupling_held_start() -> Result<String, String> {
    let held = "[initial]\nv = \"gravity\"\n";
    let runs = [
        ("Jacobi", JACOBI, ""),
        ("Gauss-Seidel", GAUSS_SEIDEL, ""),
        ("dependency order (OMSimulator's)", DEPENDENCY_ORDER, ""),
        ("Jacobi, first-order hold", JACOBI, FIRST_ORDER),
        ("Gauss-Seidel, first-order hold", GAUSS_SEIDEL, FIRST_ORDER),
        (
            "dependency order, first-order hold",
            DEPENDENCY_ORDER,
            FIRST_ORDER,
        ),
    ];
    let mut table = Vec::new();
    for (qddot, more) in [("connected", ""), ("not connected", NOT_CONNECTED)] {
        for (master, set, hold) in runs {
            let run = simulated(SEVEN_LINK, &format!("{hold}{held}{set}{more}"))?;
            table.push(vec![
                master.into(),
                qddot.into(),
                late(&run),
                cell(&run, |f| error(f.peak)),
                cell(&run, |f| newton_metres(f.settled_step)),
            ]);
        }
    }
    Ok(markdown(
        &[
            "master",
            "`qddot`",
            "`‖e‖` on [3, 6] s",
            "peak `‖e‖`",
            "largest torque step after 10 ms",
        ],
        table,
    ))
}

/// Each of the two timings told, right and wrong, under the two orders.
fn acceleration_timing() -> Result<String, String> {
    let mut table = Vec::new();
    for (hands, master) in [
        ("`q''` of the step just ended (Jacobi, an arm FMU)", JACOBI),
        (
            "`q''` under the torque acting from now on (Gauss-Seidel)",
            GAUSS_SEIDEL,
        ),
    ] {
        for (i, (arm, base)) in [
            ("the 2-DOF reference arm", TWO_LINK),
            ("the 7-joint tapered planar arm", SEVEN_LINK),
        ]
        .into_iter()
        .enumerate()
        {
            let told = |timing: &str| {
                let setting =
                    format!("acceleration_timing = \"{timing}\"\njump_estimate = \"inertia\"");
                simulated(base, &format!("{master}{}", controller(&setting)))
            };
            let (current, previous) = (told("current")?, told("previous-torque")?);
            table.push(vec![
                if i == 0 { hands.into() } else { "same".into() },
                arm.into(),
                late_and_step(&current),
                late_and_step(&previous),
            ]);
        }
    }
    Ok(markdown(
        &["the master hands", "arm", "with 0", "with 1"],
        table,
    ))
}

fn jump_estimate() -> Result<String, String> {
    let told = format!("hold = \"zero-order\"\n{JACOBI}");
    let mut table = Vec::new();
    for (arm, base) in [
        ("the 2-DOF reference arm", TWO_LINK),
        (
            "the 3-link arm of `examples/scenarios/three_link.toml`, zero-order hold",
            THREE_LINK,
        ),
        ("the 7-joint tapered planar arm", SEVEN_LINK),
    ] {
        let timing = "acceleration_timing = \"previous-torque\"\n";
        let inertia = simulated(
            base,
            &format!(
                "{told}{}",
                controller(&format!("{timing}jump_estimate = \"inertia\""))
            ),
        )?;
        let identified = simulated(
            base,
            &format!(
                "{told}{}",
                controller(&format!("{timing}jump_estimate = \"identified\""))
            ),
        )?;
        table.push(vec![arm.into(), late(&inertia), late_and_step(&identified)]);
    }
    Ok(markdown(
        &[
            "arm",
            "`jump_estimate = 0` (`dv / mu`)",
            "`jump_estimate = 1` (identified)",
        ],
        table,
    ))
}

/// The scenarios of `simulate` through the pair, with the timing told.
fn pair() -> Result<String, String> {
    let rows = [
        (
            "the section 7 2-DOF scenario (`examples/scenarios/two_link_sines.json`)",
            "Jacobi",
            "`acceleration_timing = 1`",
            TWO_LINK,
            JACOBI,
            "acceleration_timing = \"previous-torque\"\njump_estimate = \"inertia\"",
        ),
        (
            "same",
            "Jacobi",
            "`acceleration_timing = 0`",
            TWO_LINK,
            JACOBI,
            "acceleration_timing = \"current\"",
        ),
        (
            "same",
            "Gauss-Seidel",
            "`acceleration_timing = 0`",
            TWO_LINK,
            GAUSS_SEIDEL,
            "acceleration_timing = \"current\"",
        ),
        (
            "the 7-joint tapered planar arm (`figures/scenarios/seven_link.toml`), scalar estimate",
            "Jacobi",
            "`acceleration_timing = 1`",
            SEVEN_LINK,
            JACOBI,
            "acceleration_timing = \"previous-torque\"\njump_estimate = \"inertia\"",
        ),
        (
            "same",
            "Jacobi",
            "`acceleration_timing = 1`, `jump_estimate = 1`",
            SEVEN_LINK,
            JACOBI,
            "acceleration_timing = \"previous-torque\"\njump_estimate = \"identified\"",
        ),
        (
            "same",
            "Gauss-Seidel",
            "`acceleration_timing = 0`",
            SEVEN_LINK,
            GAUSS_SEIDEL,
            "acceleration_timing = \"current\"",
        ),
    ];
    let mut table = Vec::new();
    for (scenario, master, setting, base, set, told) in rows {
        let outcome = simulated(base, &format!("{set}{}", controller(told)))?;
        table.push(vec![
            scenario.into(),
            master.into(),
            setting.into(),
            late(&outcome),
            step(&outcome),
        ]);
    }
    Ok(markdown(
        &[
            "scenario",
            "master",
            "told",
            "`‖e‖` on [3, 6] s",
            "largest torque step",
        ],
        table,
    ))
}

/// The real arms of `examples/urdf` through the pair with both rules, with
/// the implicit rule only, and in the tool's loop with a first-order hold.
fn urdf() -> Result<String, String> {
    let implicit = controller("discretization = \"implicit\"\ntorque_output = \"reached\"");
    let ramped = "hold = \"first-order\"\n[cosimulation]\nmaster = \"in-process\"\n";
    let mut table = Vec::new();
    for (arm, base) in [("Franka Panda", PANDA), ("UR5", UR5)] {
        table.push(vec![
            arm.into(),
            late_and_step(&simulated(base, "")?),
            late(&simulated(base, &implicit)?),
            late(&simulated(base, ramped)?),
        ]);
    }
    Ok(markdown(
        &[
            "arm",
            "pair under the Jacobi master (arm FMU from the URDF, torque held), defaults (inferred: the predictive rule, the mean to hold)",
            "same, implicit rule only (`discretization = 0`, `torque_output = 0`)",
            "tool's loop, first-order hold, defaults (inferred: the torque reached)",
        ],
        table,
    ))
}

/// The tool's loop on the 2-DOF arm: first-order hold, 4 RK4 sub-steps.
fn in_process(h: f64, more: &str) -> String {
    format!("step = {h}\nhold = \"first-order\"\nsubsteps = 4\n{more}[cosimulation]\nmaster = \"in-process\"\n")
}

fn from_four_and_variation(outcome: &Result<Figures, String>) -> String {
    cell(outcome, |f| {
        format!("{} ({:.0} N m)", error(f.from_four), f.variation)
    })
}

fn estimation() -> Result<String, String> {
    let rows = [
        ("nothing", ""),
        (
            "reference derivatives",
            "reference_derivatives = \"estimated\"",
        ),
        (
            "acceleration, step means (`2`)",
            "acceleration_source = \"step-means\"",
        ),
        (
            "acceleration, differentiator (`1`)",
            "acceleration_source = \"differentiator\"",
        ),
        (
            "both, step means",
            "acceleration_source = \"step-means\"\nreference_derivatives = \"estimated\"",
        ),
        (
            "both, differentiator",
            "acceleration_source = \"differentiator\"\nreference_derivatives = \"estimated\"",
        ),
    ];
    let mut table = Vec::new();
    for (what, set) in rows {
        let mut row = vec![what.to_string()];
        for h in [1e-3, 5e-4, 2.5e-4] {
            row.push(from_four_and_variation(&simulated(
                TWO_LINK,
                &format!("{}{}", in_process(h, ""), controller(set)),
            )?));
        }
        table.push(row);
    }
    Ok(markdown(
        &["what is estimated", "h = 1 ms", "h = 0.5 ms", "h = 0.25 ms"],
        table,
    ))
}

fn estimation_noise() -> Result<String, String> {
    let mut table = Vec::new();
    for eps in [1e-6, 1e-5, 1e-4] {
        let noise = format!("[noise]\nposition = {eps:e}\nvelocity = {eps:e}\nseed = 7\n");
        let mut row = vec![format!("{eps:.0e}")];
        for source in ["input", "step-means", "differentiator"] {
            let set = format!(
                "{}{noise}{}",
                in_process(1e-3, ""),
                controller(&format!("acceleration_source = \"{source}\""))
            );
            row.push(from_four_and_variation(&simulated(TWO_LINK, &set)?));
        }
        table.push(row);
    }
    Ok(markdown(
        &[
            "`eps` (rad, rad/s)",
            "`q''` measured",
            "step means",
            "differentiator",
        ],
        table,
    ))
}

fn acceleration_source() -> Result<String, String> {
    let means = controller("acceleration_source = \"step-means\"");
    let differentiator = controller("acceleration_source = \"differentiator\"");
    let rows = vec![
        vec![
            "Rust master, Jacobi".into(),
            late(&simulated(TWO_LINK, &format!("{JACOBI}{means}"))?),
            late(&simulated(TWO_LINK, &format!("{JACOBI}{differentiator}"))?),
        ],
        vec![
            "Rust master, Gauss-Seidel".into(),
            late(&simulated(TWO_LINK, &format!("{GAUSS_SEIDEL}{means}"))?),
            late(&simulated(
                TWO_LINK,
                &format!("{GAUSS_SEIDEL}{differentiator}"),
            )?),
        ],
        vec![
            "fmpy `simulate_ssp` (SSP file)".into(),
            error(fmpy_ssp(TWO_LINK, &format!("{JACOBI}{means}"))?.late),
            error(fmpy_ssp(TWO_LINK, &format!("{JACOBI}{differentiator}"))?.late),
        ],
    ];
    Ok(markdown(&["master", "step means", "differentiator"], rows))
}

/// The 2-DOF scenario's SSP file (`package --system`) in the masters that
/// read one.
fn ssp() -> Result<String, String> {
    let rows = [
        (
            "the Rust master, Jacobi",
            "`through_ssp(path, Coupling::Jacobi, 1e-3)`",
            Ok(rust_ssp(TWO_LINK, "", Coupling::Jacobi)?),
        ),
        (
            "the Rust master, Gauss-Seidel (file from a `master = \"gauss-seidel\"` scenario)",
            "`through_ssp(path, Coupling::GaussSeidel, 1e-3)`",
            Ok(rust_ssp(TWO_LINK, GAUSS_SEIDEL, Coupling::GaussSeidel)?),
        ),
        (
            "the Rust master, dependency order (file from a `master = \"dependency-order\"` scenario)",
            "`through_ssp(path, Coupling::DependencyOrder, 1e-3)`",
            Ok(rust_ssp(TWO_LINK, DEPENDENCY_ORDER, Coupling::DependencyOrder)?),
        ),
        (
            "fmpy 0.3.32 `simulate_ssp`",
            "as above; `read_ssd` validates the schema, `validate_fmu` each FMU",
            Ok(fmpy_ssp(TWO_LINK, "")?),
        ),
        (
            "cofmpy 0.2.0 (cofmupy 1.0.0), its default master",
            "`Coordinator().start(config)` with the file's FMUs, Real start values and connections, `run_simulation(1e-3, 6.0)`",
            Ok(cofmpy_ssp(TWO_LINK, "")?.figures),
        ),
    ];
    let table = rows
        .into_iter()
        .map(|(master, how, outcome)| {
            vec![master.into(), how.into(), late(&outcome), step(&outcome)]
        })
        .collect();
    Ok(markdown(
        &["master", "how", "`‖e‖` on [3, 6] s", "largest torque step"],
        table,
    ))
}

/// The SSP files of several arms, `qddot` connected and not, their FMUs
/// coupled by cofmpy, beside the Rust master's Jacobi run of the same file.
fn cofmpy() -> Result<String, String> {
    let arms = [
        ("2-DOF reference arm", TWO_LINK),
        ("7-joint tapered planar arm, scalar estimate", SEVEN_LINK),
        ("Franka Panda, nominal model packaged", PANDA),
        ("UR5, nominal model packaged", UR5),
    ];
    let not_connected = format!("{JACOBI}{NOT_CONNECTED}");
    let mut table = Vec::new();
    for (qddot, set) in [("connected", ""), ("not connected", not_connected.as_str())] {
        for (arm, base) in arms {
            let run = cofmpy_ssp(base, set)?;
            let rust = rust_ssp(base, set, Coupling::Jacobi)?;
            table.push(vec![
                arm.into(),
                qddot.into(),
                error(run.figures.late),
                error(run.ahead),
                error(rust.late),
                newton_metres(run.figures.step),
                newton_metres(run.figures.settled_step),
            ]);
        }
    }
    Ok(markdown(
        &[
            "arm",
            "`qddot`",
            "`‖e‖` on [3, 6] s",
            "`‖q(t) - q_d(t + h)‖` on [3, 6] s",
            "the Rust master, Jacobi, same file",
            "largest torque step",
            "after the first 10 ms",
        ],
        table,
    ))
}
