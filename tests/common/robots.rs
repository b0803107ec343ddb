//! The arms of example-robot-data, where Python finds their URDF files (tests and benchmarks).
#![allow(dead_code)]

use std::path::PathBuf;

/// A URDF of the example-robot-data package, where Python finds it.
pub fn example_robot_urdf(relative: &str) -> Option<PathBuf> {
    let program = format!(
        "import importlib.metadata as m; print(next(str(f.locate()) for f in m.files('example-robot-data') if str(f).endswith('robots/{relative}')))"
    );
    let output = std::process::Command::new("python3")
        .args(["-c", &program])
        .output()
        .ok()?;
    let path = PathBuf::from(String::from_utf8(output.stdout).ok()?.trim());
    path.exists().then_some(path)
}

/// The Franka Panda of example-robot-data with its fingers locked, as a
/// chain (nominal masses `mass_scale` times the file's).
pub fn panda_chain(mass_scale: f64) -> Option<ftc_dynamics::ChainDefinition> {
    let urdf = example_robot_urdf("panda_description/urdf/panda.urdf")?;
    Some(ftc_dynamics::ChainDefinition {
        file: urdf.to_string_lossy().into_owned(),
        joints: (1..=7).map(|i| format!("panda_joint{i}")).collect(),
        locked: [
            ("panda_finger_joint1".to_string(), 0.02),
            ("panda_finger_joint2".to_string(), 0.02),
        ]
        .into(),
        gravity: 9.81,
        mass_scales: vec![mass_scale; 7],
        payload: None,
    })
}
