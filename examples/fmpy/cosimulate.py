"""Couples FiniteTimeController.fmu with a Python model of a 2-DOF vertical arm
through fmpy, the way a Python user would: instantiate, set parameters, then at
every 1 ms step set q, q', q'', q_d and its derivatives, call doStep, read the
torque v and its rate, and integrate the arm under the ramping torque.

    cargo run --release -- package --dof 2 --out FiniteTimeController.fmu
    python3 examples/fmpy/cosimulate.py FiniteTimeController.fmu --plot tracking.png

Options: --payload KG (a tip payload the controller is not told about),
--set NAME=VALUE (any FMU parameter), --hold zoh|foh, --duration S,
--expect-final E (exit 1 unless the final tracking error is at most E).
"""
import argparse
import math
import os
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "campaign"))
from arm import Arm, reference  # noqa: E402

MOTION = ("q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot")


def cosimulate(fmu_path, arm, parameters, hold="foh", duration=6.0, h=1e-3):
    description = read_model_description(fmu_path)
    variables = {v.name: v for v in description.modelVariables}
    folder = extract(fmu_path)
    fmu = FMU2Slave(
        guid=description.guid,
        unzipDirectory=folder,
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="controller",
    )
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        for name, value in parameters.items():
            if name not in variables:
                raise SystemExit(f"--set {name}: the FMU has no such parameter")
            variable = variables[name]
            if variable.type == "Integer":
                fmu.setInteger([variable.valueReference], [int(value)])
            else:
                fmu.setReal([variable.valueReference], [float(value)])
        fmu.exitInitializationMode()

        inputs = [variables[f"{name}[{i}]"].valueReference for name in MOTION for i in (1, 2)]
        torque = [variables[f"v[{i}]"].valueReference for i in (1, 2)]
        t, q, dq = 0.0, [0.3, -0.4], [0.0, 0.0]
        v = fmu.getReal(torque)
        history = [(t, q, v, math.hypot(q[0] - reference(0)[0][0], q[1] - reference(0)[0][1]))]
        for _ in range(round(duration / h)):
            ddq = arm.acceleration(t, q, dq, v)
            q_d = reference(t)
            fmu.setReal(inputs, q + dq + ddq + q_d[0] + q_d[1] + q_d[2] + q_d[3])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            v_next = fmu.getReal(torque)
            rate = fmu.getRealOutputDerivatives(torque, [1, 1]) if hold == "foh" else [0.0, 0.0]
            q, dq = arm.step(t, h, q, dq, v, rate, 4)
            t += h
            v = v_next
            e = [q[i] - reference(t)[0][i] for i in range(2)]
            history.append((t, q, v, math.hypot(*e)))
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)
    return history


def settling_time(history, threshold):
    above = [k for k, (_, _, _, e) in enumerate(history) if e > threshold]
    if not above:
        return 0.0
    return history[above[-1] + 1][0] if above[-1] + 1 < len(history) else None


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("fmu")
    parser.add_argument("--payload", type=float, default=0.0)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    parser.add_argument("--hold", choices=("zoh", "foh"), default="foh")
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--plot")
    parser.add_argument("--expect-final", type=float)
    args = parser.parse_args()
    parameters = dict(item.split("=", 1) for item in args.set)
    history = cosimulate(args.fmu, Arm(payload=args.payload), parameters, args.hold, args.duration)

    final = history[-1][3]
    variation = sum(abs(b[2][i] - a[2][i]) for a, b in zip(history, history[1:]) for i in range(2))
    print(f"2-DOF arm, payload {args.payload} kg, {args.hold}, {args.duration} s at h = 1 ms")
    for threshold in (1e-2, 1e-4, 1e-6):
        when = settling_time(history, threshold)
        print(f"  ||e|| <= {threshold:.0e} from {'never' if when is None else f'{when:.3f} s'}")
    print(f"  final ||e|| = {final:.3e} rad, total variation of v = {variation:.1f} N m")

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        times = [row[0] for row in history]
        figure, (error_axis, torque_axis) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        error_axis.semilogy(times, [max(row[3], 1e-12) for row in history])
        error_axis.set_ylabel("||e|| [rad]")
        for i in range(2):
            torque_axis.plot(times, [row[2][i] for row in history], label=f"v[{i + 1}]")
        torque_axis.set_ylabel("v [N m]")
        torque_axis.set_xlabel("t [s]")
        torque_axis.legend()
        figure.tight_layout()
        figure.savefig(args.plot, dpi=110)
        print(f"  wrote {args.plot}")

    if args.expect_final is not None and not final <= args.expect_final:
        print(f"final ||e|| {final:.3e} is above the expected {args.expect_final:.1e}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
