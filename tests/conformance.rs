//! One open-loop input signal (tests/data/open_loop_2dof.csv) through every
//! master: fmpy, libcosim, the FMU container of fmu-manipulation-toolbox
//! (tests/python/conformance.py, which also runs its checker), and the Rust
//! master here; each gives fmpy's torques: bit for bit (the Rust master, the
//! container) or to 1e-13 (libcosim, on its nanosecond grid).

mod common;

use ftc_master::Fmu;
use std::path::Path;

#[test]
fn every_master_gives_fmpys_torques() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let signal_path = root.join("tests/data/open_loop_2dof.csv");
    let packaged = common::package(2);
    let folder = tempfile::tempdir().unwrap();
    let fmpy_torques = folder.path().join("fmpy.csv");
    let (ok, stdout, stderr) = common::python(
        "conformance.py",
        &[
            packaged.path.as_os_str(),
            "--torques".as_ref(),
            fmpy_torques.as_os_str(),
        ],
    );
    println!("{stdout}");
    assert!(
        ok,
        "a master differs from fmpy or failed (pip install -r tests/python/requirements.txt):\n{stdout}\n{stderr}"
    );

    let (_, reference) = common::read_csv(&fmpy_torques);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let torques = common::open_loop_torques(&fmu, &signal_path);
    let largest = common::largest_difference(&torques, &common::without_time(&reference));
    assert_eq!(reference.len(), torques.len());
    println!(
        "| the Rust master (ftc-master) | {} | {largest:.1e} |",
        reference.len()
    );
    assert_eq!(largest, 0.0, "the Rust master differs from fmpy");
}
