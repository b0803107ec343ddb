"""Reference dynamics from Pinocchio for the URDF arms example-robot-data
installs: for random states, the mass matrix, inverse dynamics, forward
dynamics and the rate of the inverse dynamics along the motion,
F = dtau/dq q' + dtau/dq' q'' (so that F = d/dt[M q'' + H + G] - M q''').

    python3 tests/python/pinocchio_reference.py ROBOT OUT.json [--samples N] [--seed S]

ROBOT is panda (fingers locked), ur5 or kinova (its fingers are fixed joints).
"""
import argparse
import importlib.metadata
import json

import numpy as np
import pinocchio as pin

ROBOTS = {
    "panda": (
        "panda_description/urdf/panda.urdf",
        [f"panda_joint{i}" for i in range(1, 8)],
        {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.03},
    ),
    "ur5": (
        "ur_description/urdf/ur5_robot.urdf",
        ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
         "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"],
        {},
    ),
    "kinova": (
        "kinova_description/robots/kinova.urdf",
        [f"j2s6s200_joint_{i}" for i in range(1, 7)],
        {},
    ),
}


def urdf_path(relative):
    for file in importlib.metadata.files("example-robot-data"):
        if str(file).endswith("robots/" + relative):
            return str(file.locate())
    raise SystemExit(f"example-robot-data has no {relative}: pip install example-robot-data")


def configuration(model, angles):
    """Pinocchio's q for joint angles: continuous joints are (cos, sin)."""
    q = []
    for joint, angle in zip(model.joints[1:], angles):
        if joint.nq == 2:
            q += [np.cos(angle), np.sin(angle)]
        else:
            q.append(angle)
    return np.array(q)


def reduced_model(robot):
    """The robot's model moved by its controlled joints, the others locked:
    (model, URDF path, controlled joints, locked values)."""
    relative, controlled, locked = ROBOTS[robot]
    path = urdf_path(relative)
    full = pin.buildModelFromUrdf(path)
    reference = pin.neutral(full)
    for name, value in locked.items():
        joint = full.joints[full.getJointId(name)]
        reference[joint.idx_q] = value
    to_lock = [full.getJointId(n) for n in full.names[1:] if n not in controlled]
    model = pin.buildReducedModel(full, to_lock, reference)
    assert list(model.names[1:]) == controlled, list(model.names[1:])
    return model, path, controlled, locked


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("robot", choices=sorted(ROBOTS))
    parser.add_argument("out")
    parser.add_argument("--samples", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    model, path, controlled, locked = reduced_model(args.robot)
    data = model.createData()
    rng = np.random.default_rng(args.seed)
    n = model.nv
    samples = []
    for _ in range(args.samples):
        angles = rng.uniform(-np.pi, np.pi, n)
        q = configuration(model, angles)
        v, a, tau_in = rng.uniform(-2, 2, n), rng.uniform(-5, 5, n), rng.uniform(-20, 20, n)
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        tau = pin.rnea(model, data, q, v, a).copy()
        pin.computeRNEADerivatives(model, data, q, v, a)
        rate = data.dtau_dq @ v + data.dtau_dv @ a
        qddot = pin.aba(model, data, q, v, tau_in).copy()
        samples.append({
            "q": angles.tolist(), "qdot": v.tolist(), "qddot": a.tolist(), "tau_in": tau_in.tolist(),
            "mass_matrix": mass.flatten().tolist(), "tau": tau.tolist(), "rate": rate.tolist(),
            "forward": qddot.tolist(),
        })
    with open(args.out, "w") as f:
        json.dump({"urdf": path, "joints": controlled, "locked": locked,
                   "gravity": list(model.gravity.linear), "samples": samples}, f)
    print(f"{args.robot}: {len(samples)} states from {path}")


if __name__ == "__main__":
    main()
