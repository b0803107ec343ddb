//! The FMU under an importer this project did not write: fmpy validates it and
//! co-simulates it with a Python arm model (tests/python/fmpy_cosim.py).
//! Needs `pip install -r tests/python/requirements.txt`.

mod common;

use std::process::Command;

#[test]
fn fmpy_validates_and_cosimulates_the_fmu() {
    let packaged = common::package(2);
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/fmpy_cosim.py");
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let output = Command::new(&python)
        .arg(&script)
        .arg(&packaged.path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    let (stdout, stderr) = (
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr),
    );
    println!("{stdout}");
    assert!(
        !stderr.contains("No module named 'fmpy'"),
        "fmpy is not installed: pip install -r tests/python/requirements.txt"
    );
    assert!(
        output.status.success(),
        "the fmpy co-simulation failed:\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("fmpy.validate_fmu: no problems"),
        "{stdout}"
    );
    assert!(stdout.contains("fmpy co-simulation: ok"), "{stdout}");
}
