//! The FMU under an importer this project did not write: fmpy validates it and
//! co-simulates it with a Python arm model (tests/python/fmpy_cosim.py).
//! Needs `pip install -r tests/python/requirements.txt`.

mod common;

#[test]
fn fmpy_validates_and_cosimulates_the_fmu() {
    let packaged = common::package(2);
    let (ok, stdout, stderr) = common::python("fmpy_cosim.py", &[packaged.path.as_os_str()]);
    println!("{stdout}");
    assert!(
        !stderr.contains("No module named 'fmpy'"),
        "fmpy is not installed: pip install -r tests/python/requirements.txt"
    );
    assert!(ok, "the fmpy co-simulation failed:\n{stdout}\n{stderr}");
    assert!(
        stdout.contains("fmpy.validate_fmu: no problems"),
        "{stdout}"
    );
    assert!(stdout.contains("fmpy co-simulation: ok"), "{stdout}");
}
