//! `cargo run --release -p packaging -- [--dof N] [--out PATH]`
//!
//! Also `--write-description` (regenerates modelDescription/modelDescription.xml,
//! the description for 2 joints kept in the repository) and
//! `--print-variable-table` (the README's table).

use finite_time_controller::fmu::description::model_description;
use finite_time_controller::fmu::documentation::markdown_table;
use finite_time_controller::package;
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str =
    "usage: packaging [--dof N] [--out PATH] | --write-description | --print-variable-table
  --dof N                 number of joints (default 2)
  --out PATH              where to write the .fmu (default target/fmu/FiniteTimeController.fmu)
  --write-description     regenerate modelDescription/modelDescription.xml (2 joints)
  --print-variable-table  print the variable table in Markdown";

enum Command {
    Package { dof: usize, out: PathBuf },
    WriteDescription,
    PrintVariableTable,
}

fn parse(mut args: impl Iterator<Item = String>) -> Result<Command, String> {
    let (mut dof, mut out) = (2, package::default_fmu_path());
    while let Some(arg) = args.next() {
        let mut value = |flag: &str| args.next().ok_or_else(|| format!("{flag} needs a value"));
        match arg.as_str() {
            "--dof" => {
                let text = value("--dof")?;
                dof = text
                    .parse()
                    .map_err(|_| format!("--dof {text}: expected a whole number of joints"))?;
            }
            "--out" => out = PathBuf::from(value("--out")?),
            "--write-description" => return Ok(Command::WriteDescription),
            "--print-variable-table" => return Ok(Command::PrintVariableTable),
            "-h" | "--help" => return Err(String::new()),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(Command::Package { dof, out })
}

fn run(command: Command) -> Result<String, String> {
    match command {
        Command::Package { dof, out } => {
            let library = package::build_shared_library()?;
            package::write_fmu(dof, &library, &out)?;
            Ok(format!("wrote {} ({dof} joints)", out.display()))
        }
        Command::WriteDescription => {
            let path = package::kept_description_path();
            std::fs::write(&path, model_description(2).0)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            Ok(format!("wrote {}", path.display()))
        }
        Command::PrintVariableTable => Ok(markdown_table()),
    }
}

fn main() -> ExitCode {
    let outcome = parse(std::env::args().skip(1)).map_err(|message| {
        if message.is_empty() {
            USAGE.to_string()
        } else {
            format!("error: {message}\n{USAGE}")
        }
    });
    match outcome.and_then(|command| run(command).map_err(|e| format!("error: {e}"))) {
        Ok(text) => {
            println!("{text}");
            ExitCode::SUCCESS
        }
        Err(text) => {
            eprintln!("{text}");
            ExitCode::FAILURE
        }
    }
}
