//! `cargo run --release -p ftc-figures`: runs the scenarios behind the figure
//! tables of README.md and docs/ and writes the tables where the docs mark
//! them; with `--check`, writes nothing and fails when a doc's table differs
//! from what the code gives.

mod docs;
mod runs;
mod tables;

use std::path::Path;
use std::process::ExitCode;

const USAGE: &str = "usage: ftc-figures [--check] [--only TABLE]";

fn main() -> ExitCode {
    let mut check = false;
    let mut only = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--check" => check = true,
            "--only" => only = args.next(),
            _ => {
                eprintln!("{arg}: unknown argument\n{USAGE}");
                return ExitCode::from(2);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let root = root.canonicalize().unwrap_or(root);
    match docs::update(&root, only.as_deref(), check) {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("{message}");
            ExitCode::FAILURE
        }
    }
}
