//! The URDF dynamics' cost per evaluation on the Franka Panda, beside
//! Pinocchio's measured in the same run through its Python binding
//! (benches/pinocchio_cost.py), the binding's call overhead measured and
//! taken off. `cargo bench --bench dynamics`.

#[path = "../tests/common/robots.rs"]
mod robots;

use ftc_dynamics::{crba, forward_dynamics, inverse_dynamics_rate, rnea, Data, JointMotion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Instant;

struct State {
    q: Vec<f64>,
    qdot: Vec<f64>,
    qddot: Vec<f64>,
    tau: Vec<f64>,
}

impl State {
    fn motion(&self) -> JointMotion<'_> {
        JointMotion {
            q: &self.q,
            qdot: &self.qdot,
            qddot: &self.qddot,
        }
    }
}

/// The best of five runs of `passes` passes over the states, in ns per call.
fn per_call(states: &[State], passes: usize, mut evaluate: impl FnMut(&State)) -> f64 {
    (0..5)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..passes {
                states.iter().for_each(&mut evaluate);
            }
            start.elapsed().as_nanos() as f64 / (passes * states.len()) as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let Some(chain) = robots::panda_chain(1.0) else {
        eprintln!("no Panda URDF: pip install -r tests/python/requirements.txt");
        return;
    };
    let model = chain.load(std::path::Path::new("")).unwrap();
    let n = model.joints.len();
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    let mut draw =
        |range: f64| -> Vec<f64> { (0..n).map(|_| rng.random_range(-range..range)).collect() };
    let states: Vec<State> = (0..20)
        .map(|_| State {
            q: draw(std::f64::consts::PI),
            qdot: draw(2.0),
            qddot: draw(5.0),
            tau: draw(20.0),
        })
        .collect();
    let mut data = Data::new(&model);
    let (mut out, mut rate) = (vec![0.0; n], vec![0.0; n]);
    let passes = 20_000;
    let ours = [
        (
            "mass matrix (CRBA)",
            per_call(&states, passes, |s| {
                crba(&model, &mut data, &s.q);
                black_box(data.mass_matrix()[0]);
            }),
        ),
        (
            "inverse dynamics (RNEA)",
            per_call(&states, passes, |s| {
                rnea(&model, &mut data, s.motion(), &mut out);
                black_box(out[0]);
            }),
        ),
        (
            "forward dynamics",
            per_call(&states, passes, |s| {
                forward_dynamics(&model, &mut data, &s.q, &s.qdot, &s.tau, &mut out);
                black_box(out[0]);
            }),
        ),
        (
            "F, the rate of the inverse dynamics (with it)",
            per_call(&states, passes, |s| {
                inverse_dynamics_rate(&model, &mut data, s.motion(), &mut out, &mut rate);
                black_box(rate[0]);
            }),
        ),
    ];

    let folder = tempfile::tempdir().unwrap();
    let samples = folder.path().join("states.json");
    let json: Vec<serde_json::Value> = states
        .iter()
        .map(|s| serde_json::json!({"q": s.q, "qdot": s.qdot, "qddot": s.qddot, "tau": s.tau}))
        .collect();
    std::fs::write(&samples, serde_json::to_string(&json).unwrap()).unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/pinocchio_cost.py");
    let output = std::process::Command::new("python3")
        .arg(&script)
        .arg("panda")
        .arg(&samples)
        .output()
        .expect("python3 runs");
    if !output.status.success() {
        eprintln!(
            "Pinocchio's side failed:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
        return;
    }
    let theirs: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let cost = |key: &str| theirs[key].as_f64().unwrap();
    let overhead = cost("overhead");
    println!(
        "Franka Panda, {n} joints, 20 random states; Pinocchio {} through Python, its call overhead {overhead:.0} ns taken off\n",
        theirs["pinocchio"].as_str().unwrap_or("?")
    );
    println!("| evaluation | this crate | Pinocchio, Python call | Pinocchio less the overhead | ratio |");
    println!("|---|---|---|---|---|");
    for ((name, mine), key) in ours.iter().zip(["crba", "rnea", "aba", "rnea_derivatives"]) {
        let pinocchio = cost(key);
        let net = pinocchio - overhead;
        println!(
            "| {name} | {mine:.0} ns | {pinocchio:.0} ns | {net:.0} ns | {:.2} |",
            mine / net
        );
    }
}
