"""A real arm in Python, the controller as an FMU: fmpy couples the
controller FMU, with the arm's nominal model packaged in it, to the arm
simulated by Pinocchio from the same URDF (true masses, a disturbance the
controller is only given a bound of), the arm holding the torque over each
1 ms step. In Jacobi order (the default) both read each other's values at t,
then both step; in Gauss-Seidel order the controller steps first and the arm
then holds the torque it just computed. The controller is told neither.

    python3 examples/urdf/fmpy_pinocchio.py panda [--order gauss-seidel] [--tool finite-time-controller]

The tool writes the FMU (`package --urdf`) and samples the bounds
(`bounds --urdf --json`). Prints max ||e|| on [3, 6] s and the largest
torque step (rad, N m); --expect-max E exits 1 unless max ||e|| on [3, 6] s
<= E.
"""
import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, str(Path(__file__).resolve().parent))
from arms import ARMS, sines, urdf_path  # noqa: E402

STEP = 1e-3
DURATION = 6.0


def chain_arguments(arm):
    arguments = ["--urdf", urdf_path(arm["urdf"]), "--joints", ",".join(arm["joints"])]
    for joint, value in arm["locked"].items():
        arguments += ["--lock", f"{joint}={value}"]
    return arguments + ["--mass-scale", str(arm["mass_scale"])]


def arm_model(arm):
    """The arm as Pinocchio reads it, the joints not controlled locked."""
    full = pin.buildModelFromUrdf(urdf_path(arm["urdf"]))
    reference = pin.neutral(full)
    for joint, value in arm["locked"].items():
        reference[full.joints[full.getJointId(joint)].idx_q] = value
    to_lock = [full.getJointId(j) for j in full.names[1:] if j not in arm["joints"]]
    return pin.buildReducedModel(full, to_lock, reference)


class Plant:
    """The arm under the torque v plus a disturbance d_i = a_i (1 + t) sin(2 t + i),
    integrated by RK4 with the torque held over a step."""

    def __init__(self, model, amplitudes):
        self.model, self.data = model, model.createData()
        self.amplitudes = np.array(amplitudes)
        self.phases = np.arange(len(amplitudes))

    def disturbance(self, t):
        return self.amplitudes * (1 + t) * np.sin(2 * t + self.phases)

    def acceleration(self, t, q, qdot, v):
        return pin.aba(self.model, self.data, q, qdot, v + self.disturbance(t)).copy()

    def step(self, t, q, qdot, v, h):
        f = lambda s, x, dx: (dx, self.acceleration(s, x, dx, v))  # noqa: E731
        k1 = f(t, q, qdot)
        k2 = f(t + h / 2, q + h / 2 * k1[0], qdot + h / 2 * k1[1])
        k3 = f(t + h / 2, q + h / 2 * k2[0], qdot + h / 2 * k2[1])
        k4 = f(t + h, q + h * k3[0], qdot + h * k3[1])
        return (q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
                qdot + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))


def reference(arm, t):
    """q_d and its first three derivatives: sines about the posture."""
    offsets, amplitudes, frequencies = (np.array(x) for x in sines(arm))
    w = 2 * math.pi * frequencies
    s, c = np.sin(w * t), np.cos(w * t)
    return [offsets + amplitudes * s, amplitudes * w * c,
            -amplitudes * w**2 * s, -amplitudes * w**3 * c]


def run(name, order, tool, folder):
    arm = ARMS[name]
    n = len(arm["joints"])
    fmu_path = Path(folder) / f"{name}.fmu"
    subprocess.run([tool, "package", *chain_arguments(arm), "--out", str(fmu_path)],
                   check=True, stdout=subprocess.DEVNULL)
    bounds = json.loads(subprocess.run(
        [tool, "bounds", *chain_arguments(arm), "--json", "--samples", "300"],
        check=True, capture_output=True, text=True).stdout)
    size = float(np.linalg.norm(arm["disturbance"]))
    # ||dD/dt|| <= ||a|| (1 + 2 (1 + t)) for the plant's disturbance.
    parameters = {key: bounds[key] for key in
                  ("lambda_min_invM", "lambda_max_invM", "c3", "c4", "c5")}
    parameters.update(alpha1_0=3 * size, alpha1_1=2 * size, rho_model=bounds["rho_model"])

    model = arm_model(arm)
    plant = Plant(model, arm["disturbance"])
    q = np.array(arm["posture"]) + 0.05
    qdot = np.zeros(n)
    # The torque starts at the nominal model's gravity: the true one times the scale.
    v_start = arm["mass_scale"] * pin.computeGeneralizedGravity(model, plant.data, q)

    description = read_model_description(str(fmu_path))
    variables = {v.name: v for v in description.modelVariables}
    unzipped = extract(str(fmu_path))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                    modelIdentifier=description.coSimulation.modelIdentifier,
                    instanceName="controller")
    reference_of = lambda base: [variables[f"{base}[{i}]"].valueReference for i in range(1, n + 1)]  # noqa: E731
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        for key, value in parameters.items():
            fmu.setReal([variables[key].valueReference], [value])
        fmu.setReal(reference_of("v_start"), list(v_start))
        fmu.exitInitializationMode()
        inputs = sum((reference_of(b) for b in
                      ("q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot")), [])
        torque = reference_of("v")
        y = np.array(fmu.getReal(torque))
        held = y.copy()
        late, largest_step = 0.0, 0.0
        for k in range(round(DURATION / STEP)):
            t = k * STEP
            # The arm's q'' is under the torque it held over the step that
            # just ended.
            qddot = plant.acceleration(t, q, qdot, held)
            error = float(np.linalg.norm(q - reference(arm, t)[0]))
            if t >= 3.0:
                late = max(late, error)
            if order == "jacobi":
                largest_step = max(largest_step, float(np.max(np.abs(y - held))))
                held = y
            values = np.concatenate([q, qdot, qddot, *reference(arm, t)])
            fmu.setReal(inputs, list(values))
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
            y = np.array(fmu.getReal(torque))
            if order == "gauss-seidel":
                largest_step = max(largest_step, float(np.max(np.abs(y - held))))
                held = y
            q, qdot = plant.step(t, q, qdot, held, STEP)
            if not np.all(np.isfinite(q)):
                raise SystemExit(f"{name}: the arm diverged at t = {t}")
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)
    return late, largest_step


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("arm", choices=sorted(ARMS))
    parser.add_argument("--order", choices=["jacobi", "gauss-seidel"], default="jacobi")
    parser.add_argument("--tool", default="finite-time-controller")
    parser.add_argument("--expect-max", type=float)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        late, largest_step = run(args.arm, args.order, args.tool, folder)
    print(f"{args.arm}, {args.order} order")
    print(f"max ||e|| on [3, 6] s: {late:.3g}")
    print(f"largest torque step: {largest_step:.3g}")
    if args.expect_max is not None and not late <= args.expect_max:
        raise SystemExit(f"expected max ||e|| on [3, 6] s <= {args.expect_max}")


if __name__ == "__main__":
    main()
