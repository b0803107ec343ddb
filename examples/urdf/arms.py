"""The real arms of the examples: where example-robot-data installed their
URDF files, the chain the controller moves, and the run each example makes
(sines about a bent posture, a nominal model whose masses are off)."""

import importlib.metadata

ARMS = {
    "panda": {
        "urdf": "panda_description/urdf/panda.urdf",
        "joints": [f"panda_joint{i}" for i in range(1, 8)],
        "locked": {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
        "posture": [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8],
        "disturbance": [0.5, 0.5, 0.3, 0.3, 0.1, 0.1, 0.05],
        "mass_scale": 1.1,
    },
    "ur5": {
        "urdf": "ur_description/urdf/ur5_robot.urdf",
        "joints": ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                   "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"],
        "locked": {},
        "posture": [0.0, -1.2, 1.5, -1.9, -1.57, 0.0],
        "disturbance": [1.0, 1.0, 0.5, 0.2, 0.2, 0.1],
        "mass_scale": 0.85,
    },
    "xarm7": {
        "urdf": "xarm_description/urdf/xarm7.urdf",
        "joints": [f"joint{i}" for i in range(1, 8)],
        "locked": {},
        "posture": [0.0, -0.5, 0.0, 0.8, 0.0, 1.0, 0.0],
        "disturbance": [0.5, 0.5, 0.3, 0.3, 0.1, 0.1, 0.05],
        "mass_scale": 1.1,
    },
}


def urdf_path(relative):
    for file in importlib.metadata.files("example-robot-data"):
        if str(file).endswith("robots/" + relative):
            return str(file.locate())
    raise SystemExit(f"example-robot-data has no {relative}: pip install example-robot-data")


def sines(arm):
    """Offsets, amplitudes and frequencies (Hz) of the reference, joint by joint."""
    n = len(arm["joints"])
    return arm["posture"], [(0.3, 0.2)[i % 2] for i in range(n)], [0.5 + 0.1 * i for i in range(n)]
