"""The controller FMU and the arm FMU coupled by fmpy, as a user would do it
with a hand-written loop. Jacobi order (the default): every output read,
every input set, both FMUs stepped; Gauss-Seidel order: the controller first
(the arm's qddot read after its torque input is brought up to date, since it
depends on it directly), then the arm with the controller's new torque.
fmpy validates the arm FMU first. Prints the largest ||e|| on [3, 6] s and
writes the torques, one line per step, for comparison with the Rust master.

    python3 tests/python/fmpy_pair.py FiniteTimeController.fmu ArmPlant.fmu torques.csv \
        [--order jacobi|gauss-seidel] [--acceleration-source 0|1|2] [--zero-start]
"""
import argparse
import math
import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

H, DURATION, N = 1e-3, 6.0, 2


def reference(t):
    a, w = (0.5, 0.4), (1.0, 1.5)
    return (
        [a[i] * math.sin(w[i] * t) for i in range(N)],
        [a[i] * w[i] * math.cos(w[i] * t) for i in range(N)],
        [-a[i] * w[i] ** 2 * math.sin(w[i] * t) for i in range(N)],
        [-a[i] * w[i] ** 3 * math.cos(w[i] * t) for i in range(N)],
    )


def instantiate(path, name):
    md = read_model_description(path)
    unzipdir = extract(path)
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    return slave, {v.name: v.valueReference for v in md.modelVariables}, unzipdir


def names(base):
    return [f"{base}[{i + 1}]" for i in range(N)]


def main(controller_path, arm_path, torques_path, order, acceleration_source, zero_start):
    problems = validate_fmu(arm_path)
    assert not problems, f"fmpy.validate_fmu reports {problems} for the arm FMU"
    print("fmpy.validate_fmu (arm): no problems")

    controller, cvr, cdir = instantiate(controller_path, "controller")
    arm, avr, adir = instantiate(arm_path, "arm")
    # Jacobi hands the arm's qddot of the step just ended, Gauss-Seidel the
    # one under the current torque: tell the law which.
    controller.setInteger([cvr["acceleration_timing"]], [1 if order == "jacobi" else 0])
    controller.setInteger([cvr["acceleration_source"]], [acceleration_source])
    controller.exitInitializationMode()
    arm.exitInitializationMode()

    arm_out = [avr[n] for n in names("q") + names("qdot") + names("qddot")]
    controller_in = [cvr[n] for n in names("q") + names("qdot") + names("qddot")]
    reference_in = [cvr[n] for n in names("q_d") + names("q_d_dot") + names("q_d_ddot") + names("q_d_dddot")]
    torque_out = [cvr[n] for n in names("v")]
    torque_in = [avr[n] for n in names("v")]

    steps = round(DURATION / H)
    late, rows = 0.0, []
    for k in range(steps + 1):
        t = k * H
        measured = arm.getReal(arm_out)
        v = controller.getReal(torque_out)
        q_d = reference(t)
        e = math.sqrt(sum((measured[i] - q_d[0][i]) ** 2 for i in range(N)))
        if t >= 3.0:
            late = max(late, e)
        rows.append(",".join(repr(x) for x in [t] + v))
        if k == steps:
            break
        if zero_start and k == 0:
            # As fmpy's SSP runner does: every connection starts at 0, so the
            # first step sees zeros (and the arm's torque input stays 0).
            measured, q_d = [0.0] * len(measured), ([0.0] * N,) * 4
        controller.setReal(reference_in, q_d[0] + q_d[1] + q_d[2] + q_d[3])
        if order == "jacobi":
            # Everything read above, now everything set, then both step.
            controller.setReal(controller_in, measured)
            arm.setReal(torque_in, v)
            controller.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            arm.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        else:
            arm.setReal(torque_in, v)
            controller.setReal(controller_in, arm.getReal(arm_out))
            controller.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            arm.setReal(torque_in, controller.getReal(torque_out))
            arm.doStep(currentCommunicationPoint=t, communicationStepSize=H)
    with open(torques_path, "w") as f:
        f.write("\n".join(rows) + "\n")
    for slave in (controller, arm):
        slave.terminate()
        slave.freeInstance()
    shutil.rmtree(cdir, ignore_errors=True)
    shutil.rmtree(adir, ignore_errors=True)
    print(f"fmpy {order} pair: max ||e|| on [3, 6] s = {late:.3e}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("controller")
    parser.add_argument("arm")
    parser.add_argument("torques")
    parser.add_argument("--order", choices=["jacobi", "gauss-seidel"], default="jacobi")
    parser.add_argument("--acceleration-source", type=int, default=0)
    parser.add_argument("--zero-start", action="store_true",
                        help="hand the first step zeros for every input, as fmpy's SSP runner does")
    args = parser.parse_args()
    main(args.controller, args.arm, args.torques, args.order, args.acceleration_source,
         args.zero_start)
