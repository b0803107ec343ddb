//! What a campaign's run costs in instructions (callgrind, whose counts do not
//! move with the machine's load): the 2-DOF pair of FMUs under the Jacobi
//! master beside the same scenario in the tool's own loop (the controller FMU
//! and the arm in process, the same sub-steps), and the UR5's pair loop, at
//! the figures docs/performance.md gives.

mod common;

use std::path::Path;
use std::process::Command;

/// docs/performance.md, "A campaign's run": instructions of the run's
/// loop (`law_run`: the FMUs instantiated, initialized and stepped for 6 s).
const PAIR: f64 = 161.6e6;
const IN_PROCESS: f64 = 135.5e6;
/// docs/performance.md, "A campaign's run": the UR5 of `examples/urdf` under
/// the Jacobi master, the arm's 4 RK4 sub-steps a step, and the 1 of
/// `examples/campaign/urdf.toml`.
const UR5_PAIR: f64 = 1.14e9;
const UR5_PAIR_ONE_SUBSTEP: f64 = 436e6;

fn assert_at(measured: f64, claimed: f64, what: &str) {
    assert!(
        measured <= 1.5 * claimed && measured >= claimed / 1.5,
        "the {what} loop counts {measured:.4e} instructions; the docs say {claimed:.4e}"
    );
}

fn loop_instructions(scenario: &Path) -> f64 {
    let out = scenario.with_extension("callgrind");
    let output = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg("--toggle-collect=*law_run*")
        .arg(env!("CARGO_BIN_EXE_finite-time-controller"))
        .args(["simulate", "--json", "--scenario"])
        .arg(scenario)
        .output()
        .expect("valgrind runs (tests/install.sh installs it)");
    assert!(output.status.success(), "{output:?}");
    let log = String::from_utf8_lossy(&output.stderr);
    let collected = log
        .lines()
        .find_map(|line| line.split_once("Collected : ").map(|(_, n)| n.trim()))
        .unwrap_or_else(|| panic!("no count in callgrind's log:\n{log}"));
    collected.parse().unwrap()
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "counts the optimized build: cargo test --release --test loop_instructions"
)]
fn the_pair_loop_costs_at_most_twice_the_in_process_loop() {
    let folder = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string("examples/campaign/two_link_base.toml").unwrap();
    let pair = folder.path().join("pair.toml");
    let in_process = folder.path().join("in_process.toml");
    std::fs::write(&pair, &base).unwrap();
    std::fs::write(
        &in_process,
        format!("{base}\n[cosimulation]\nmaster = \"in-process\"\n"),
    )
    .unwrap();
    let (pair, in_process) = (loop_instructions(&pair), loop_instructions(&in_process));
    println!(
        "pair {pair:.4e}, in process {in_process:.4e}: ratio {:.3}",
        pair / in_process
    );
    assert_at(pair, PAIR, "pair");
    assert_at(in_process, IN_PROCESS, "in-process");
    assert!(
        pair <= 2.0 * in_process,
        "{pair:.4e} against {in_process:.4e}"
    );
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "counts the optimized build: cargo test --release --test loop_instructions"
)]
fn the_ur5_pair_loop_costs_what_the_docs_say() {
    let folder = tempfile::tempdir().unwrap();
    let base = common::urdf_arm("ur5");
    let four = folder.path().join("ur5.toml");
    let one = folder.path().join("ur5_one_substep.toml");
    std::fs::write(&four, &base).unwrap();
    std::fs::write(&one, format!("substeps = 1\n{base}")).unwrap();
    let (four, one) = (loop_instructions(&four), loop_instructions(&one));
    println!("UR5 pair {four:.4e}, with one sub-step {one:.4e}");
    assert_at(four, UR5_PAIR, "UR5 pair");
    assert_at(one, UR5_PAIR_ONE_SUBSTEP, "UR5 pair with one sub-step");
}
