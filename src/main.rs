use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    match finite_time_controller::demo::run(Path::new("out")) {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("error: {error}");
            ExitCode::FAILURE
        }
    }
}
