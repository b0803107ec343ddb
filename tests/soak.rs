//! 10^7 FMI steps on one instance, with FMU states taken and freed along the
//! way: resident memory stays flat and every output stays finite. Ignored by
//! default (about 15 s in release); CI runs it with `--ignored`.

mod common;

use ftc_master::Fmu;

fn resident_kib() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("Linux /proc");
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4
}

#[test]
#[ignore = "long: 10^7 steps"]
fn ten_million_steps_with_flat_memory() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let slave = fmu.instantiate("soak", false).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    let names = [
        "q[1]",
        "qdot[1]",
        "qddot[1]",
        "q_d[1]",
        "q_d_dot[1]",
        "q_d_ddot[1]",
        "q_d_dddot[1]",
    ];
    let inputs: Vec<u32> = names
        .iter()
        .map(|n| fmu.value_reference(n).unwrap())
        .collect();
    let outputs: Vec<u32> = ["v[1]", "v[2]", "s[1]", "kappa"]
        .iter()
        .map(|n| fmu.value_reference(n).unwrap())
        .collect();
    let (h, steps) = (1e-3, 10_000_000usize);
    let mut out = [0.0; 4];
    let mut baseline = 0;
    for k in 0..steps {
        let t = k as f64 * h;
        // q_d = sin t; q = q_d + 1e-3 sin 7t, with consistent derivatives.
        let (s1, c1, s7, c7) = (t.sin(), t.cos(), (7.0 * t).sin(), (7.0 * t).cos());
        let values = [
            s1 + 1e-3 * s7,
            c1 + 7e-3 * c7,
            -s1 - 49e-3 * s7,
            s1,
            c1,
            -s1,
            -c1,
        ];
        slave.set_real(&inputs, &values).unwrap();
        slave.do_step(t, h).unwrap();
        if k % 10_000 == 0 {
            slave.get_real(&outputs, &mut out).unwrap();
            assert!(out.iter().all(|x| x.is_finite()), "step {k}: {out:?}");
            let state = slave.get_state().unwrap();
            drop(slave.serialize_state(&state).unwrap());
        }
        if k == 100_000 {
            baseline = resident_kib();
        }
    }
    let growth = resident_kib().saturating_sub(baseline);
    println!("10^7 steps: resident memory grew by {growth} KiB after the first 10^5; last outputs {out:?}");
    assert!(growth < 1024, "resident memory grew by {growth} KiB");
}
