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

    let (header, signal) = common::read_csv(&signal_path);
    let (_, reference) = common::read_csv(&fmpy_torques);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = fmu.instantiate("rust", false).unwrap();
    slave.setup_experiment(0.0, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    let names: Vec<&str> = header[1..].iter().map(String::as_str).collect();
    let inputs = fmu.value_references(&names).unwrap();
    let torques = fmu.value_references(&["v[1]", "v[2]"]).unwrap();
    let h = signal[1][0] - signal[0][0];
    let mut largest = 0.0f64;
    let mut v = [0.0; 2];
    for (row, expected) in signal.iter().zip(&reference) {
        slave.set_real(&inputs, &row[1..]).unwrap();
        slave.do_step(row[0], h).unwrap();
        slave.get_real(&torques, &mut v).unwrap();
        for (a, b) in v.iter().zip(&expected[1..]) {
            largest = largest.max((a - b).abs());
        }
    }
    assert_eq!(reference.len(), signal.len() - 1);
    println!(
        "| the Rust master (ftc-master) | {} | {largest:.1e} |",
        reference.len()
    );
    assert_eq!(largest, 0.0, "the Rust master differs from fmpy");
}
