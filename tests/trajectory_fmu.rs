//! The trajectory FMU on its own: its outputs are the trajectory at its time,
//! what it refuses and why, its FMU state, and a package it cannot read.

mod common;

use common::{assert_corrupted_state_refused, assert_refused, initialized};
use ftc_master::Fmu;
use ftc_sim::reference::{Reference, Sampled, Sinusoids, Trajectory};
use std::io::Write;
use std::path::{Path, PathBuf};

fn sines() -> Trajectory {
    Trajectory::Sines(Sinusoids {
        offsets: vec![0.1, -0.2],
        amplitudes: vec![0.5, 0.4],
        frequencies: vec![1.0, 1.5],
        phases: vec![0.0, 0.3],
    })
}

fn written(trajectory: &Trajectory, folder: &Path) -> PathBuf {
    let path = folder.join("JointTrajectory.fmu");
    ftc_packaging::write_trajectory_fmu(trajectory, &path).unwrap();
    path
}

fn outputs(fmu: &Fmu, n: usize) -> Vec<u32> {
    ["q_d", "q_d_dot", "q_d_ddot", "q_d_dddot"]
        .iter()
        .flat_map(|base| fmu.element_references(base, n).unwrap())
        .collect()
}

fn expected(trajectory: &Trajectory, t: f64) -> Vec<f64> {
    let r = trajectory.sample(t);
    [r.q, r.qdot, r.qddot, r.qdddot].concat()
}

#[test]
fn the_outputs_are_the_trajectory_at_the_fmus_time() {
    let sampled = Trajectory::Sampled(
        Sampled::new(
            vec![0.0, 0.5, 1.0, 2.0],
            vec![
                vec![0.0, 0.1],
                vec![0.3, 0.2],
                vec![0.1, -0.1],
                vec![0.4, 0.0],
            ],
        )
        .unwrap(),
    );
    for trajectory in [sines(), sampled] {
        let folder = tempfile::tempdir().unwrap();
        let fmu = Fmu::load(&written(&trajectory, folder.path())).unwrap();
        let slave = initialized(&fmu);
        let references = outputs(&fmu, 2);
        let mut values = vec![0.0; references.len()];
        slave.get_real(&references, &mut values).unwrap();
        assert_eq!(values, expected(&trajectory, 0.0));
        let h = 1e-3;
        let mut t = 0.0;
        for _ in 0..1234 {
            slave.do_step(t, h).unwrap();
            t += h;
        }
        slave.get_real(&references, &mut values).unwrap();
        assert_eq!(values, expected(&trajectory, t), "{trajectory:?}");
    }
}

#[test]
fn what_a_trajectory_cannot_do_is_refused_with_the_variable() {
    let folder = tempfile::tempdir().unwrap();
    let fmu = Fmu::load(&written(&sines(), folder.path())).unwrap();
    let slave = initialized(&fmu);
    let vr = |name: &str| fmu.value_reference(name).unwrap();
    assert_refused(vec![
        (
            slave.set_real(&[vr("q_d_dot[2]")], &[0.0]),
            "q_d_dot[2] is an output: it cannot be set",
        ),
        (
            slave.get_integer(&[vr("q_d[1]")], &mut [0]),
            "q_d[1] (value reference 0) is Real: read it with fmi2GetReal",
        ),
        (
            slave.get_real(&[8], &mut [0.0]),
            "value reference 8 is not a variable of this FMU (valid: 0 to 7)",
        ),
        (
            slave.do_step(1.0, 1e-3),
            "currentCommunicationPoint = 1: the FMU is at t = 0",
        ),
    ]);
}

#[test]
fn a_restored_state_is_back_at_its_time() {
    let folder = tempfile::tempdir().unwrap();
    let trajectory = sines();
    let fmu = Fmu::load(&written(&trajectory, folder.path())).unwrap();
    let slave = initialized(&fmu);
    let references = outputs(&fmu, 2);
    for k in 0..300 {
        slave.do_step(k as f64 * 1e-2, 1e-2).unwrap();
    }
    let state = slave.get_state().unwrap();
    let bytes = slave.serialize_state(&state).unwrap();
    let mut at_state = vec![0.0; references.len()];
    slave.get_real(&references, &mut at_state).unwrap();
    slave.do_step(3.0, 0.5).unwrap();
    let restored = slave.deserialize_state(&bytes).unwrap();
    slave.set_state(&restored).unwrap();
    let mut values = vec![0.0; references.len()];
    slave.get_real(&references, &mut values).unwrap();
    assert_eq!(values, at_state);
    assert_corrupted_state_refused(&slave, &bytes, bytes.len() - 1);
}

/// A trajectory file replaced by one for another number of joints no longer
/// matches the description: instantiation is refused with the reason.
#[test]
fn a_trajectory_that_does_not_match_the_description_is_refused() {
    let folder = tempfile::tempdir().unwrap();
    let path = written(&sines(), folder.path());
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let repacked = folder.path().join("repacked.fmu");
    let mut out = zip::ZipWriter::new(std::fs::File::create(&repacked).unwrap());
    let three = Trajectory::Sines(Sinusoids {
        offsets: vec![0.0; 3],
        amplitudes: vec![0.1; 3],
        frequencies: vec![1.0; 3],
        phases: vec![0.0; 3],
    });
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().to_owned();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut entry, &mut bytes).unwrap();
        if name == "resources/trajectory.json" {
            bytes = serde_json::to_vec(&three).unwrap();
        }
        let options = zip::write::SimpleFileOptions::default().unix_permissions(0o755);
        out.start_file(name, options).unwrap();
        out.write_all(&bytes).unwrap();
    }
    out.finish().unwrap();
    let fmu = Fmu::load(&repacked).unwrap();
    let message = fmu
        .instantiate("three", false)
        .err()
        .expect("instantiation should be refused")
        .messages
        .join("; ");
    assert!(
        message.contains("does not match the packaged 3-joint trajectory's")
            && message.contains("repackage the FMU"),
        "{message}"
    );
}
