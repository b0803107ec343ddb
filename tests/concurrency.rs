//! 8 threads x 100 live instances of one loaded FMU give, bit for bit, the
//! outputs that the same input sequences give an instance run alone.

mod common;

use ftc_master::{Fmu, Slave};

const STEPS: usize = 150;
const SEQUENCES: usize = 5;

struct Wiring {
    inputs: Vec<u32>,
    outputs: Vec<u32>,
}

fn wiring(fmu: &Fmu) -> Wiring {
    let inputs = [
        "q[1]", "q[2]", "qdot[1]", "qdot[2]", "qddot[1]", "qddot[2]", "q_d[1]", "q_d[2]",
    ];
    let outputs = ["v[1]", "v[2]", "s[1]", "s[2]", "kappa"];
    let find = |names: &[&str]| {
        names
            .iter()
            .map(|n| fmu.value_reference(n).unwrap())
            .collect()
    };
    Wiring {
        inputs: find(&inputs),
        outputs: find(&outputs),
    }
}

fn start<'f>(fmu: &'f Fmu, name: &str) -> Slave<'f> {
    let slave = fmu.instantiate(name, false).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    slave
}

/// One step of input sequence `sequence`; returns the outputs after it.
fn step(slave: &Slave, wiring: &Wiring, sequence: usize, k: usize) -> Vec<f64> {
    let t = k as f64 * 1e-3;
    let values: Vec<f64> = (0..wiring.inputs.len())
        .map(|i| 0.2 * ((sequence + 1) as f64 * t + i as f64).sin())
        .collect();
    slave.set_real(&wiring.inputs, &values).unwrap();
    slave.do_step(t, 1e-3).unwrap();
    let mut out = vec![0.0; wiring.outputs.len()];
    slave.get_real(&wiring.outputs, &mut out).unwrap();
    out
}

#[test]
#[allow(
    clippy::needless_range_loop,
    reason = "k is the step: it times the inputs and indexes the lone runs"
)]
fn eight_threads_of_a_hundred_instances_match_single_runs() {
    let packaged = common::package(2);
    let fmu = Fmu::load(&packaged.path).unwrap();
    let wiring = wiring(&fmu);
    let alone: Vec<Vec<Vec<f64>>> = (0..SEQUENCES)
        .map(|sequence| {
            let slave = start(&fmu, "alone");
            (0..STEPS)
                .map(|k| step(&slave, &wiring, sequence, k))
                .collect()
        })
        .collect();
    std::thread::scope(|scope| {
        for thread in 0..8 {
            let (fmu, wiring, alone) = (&fmu, &wiring, &alone);
            scope.spawn(move || {
                let slaves: Vec<Slave> = (0..100)
                    .map(|i| start(fmu, &format!("t{thread}-{i}")))
                    .collect();
                // All hundred advance together, interleaved step by step.
                for k in 0..STEPS {
                    for (i, slave) in slaves.iter().enumerate() {
                        let sequence = (thread + i) % SEQUENCES;
                        assert_eq!(
                            step(slave, wiring, sequence, k),
                            alone[sequence][k],
                            "thread {thread}, instance {i}, step {k}"
                        );
                    }
                }
            });
        }
    });
}
