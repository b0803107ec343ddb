"""Couples the controller FMU with an arm FMU and a trajectory FMU in
OMSimulator, as a user of its C API would script it (3.x: `from OMSimulator
import Capi`): a weakly coupled system, the arm's q, q', q'' and the
reference into the controller, its torque v back into the arm, 1 ms steps for
6 s. Prints the largest tracking error over the last 3 s.

    finite-time-controller package --controller-for SCENARIO --out Controller.fmu
    finite-time-controller package --plant SCENARIO --out Arm.fmu
    finite-time-controller package --trajectory SCENARIO --out Trajectory.fmu
    PYTHONPATH=path/to/omsimulator/lib python3 cosimulate_omsimulator.py Controller.fmu Arm.fmu Trajectory.fmu [--expect-late BOUND]

Any arm FMU with inputs v[i] and outputs q[i], qdot[i] (and qddot[i], if it
has them) takes the place of Arm.fmu. The results go to cosimulation.csv.
With --expect-late, the script fails when the largest error over the last
3 s is above BOUND.
"""
import argparse
import csv
import math
from xml.etree import ElementTree
import zipfile

from OMSimulator import Capi

ARM_OUTPUTS = ("q", "qdot", "qddot")
REFERENCE = ("q_d", "q_d_dot", "q_d_ddot", "q_d_dddot")
STEP, STOP = 1e-3, 6.0


def variables(fmu):
    with zipfile.ZipFile(fmu) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    return {v.get("name") for v in root.iter("ScalarVariable")}


def check(status, what):
    if status.name != "ok":
        raise SystemExit(f"OMSimulator: {what} returned {status.name}")


def main(controller, arm, trajectory, expect_late):
    names = variables(arm)
    n = sum(1 for name in names if name.startswith("v["))
    check(Capi.setTempDirectory("omsimulator-temp"), "setTempDirectory")
    check(Capi.newModel("loop"), "newModel")
    check(Capi.addSystem("loop.root", 1), "addSystem (weakly coupled)")
    for name, path in (("controller", controller), ("arm", arm), ("trajectory", trajectory)):
        check(Capi.addSubModel(f"loop.root.{name}", path), f"addSubModel {name}")
    links = [(f"arm.{base}[{i}]", f"controller.{base}[{i}]")
             for base in ARM_OUTPUTS for i in range(1, n + 1) if f"{base}[{i}]" in names]
    links += [(f"trajectory.{base}[{i}]", f"controller.{base}[{i}]")
              for base in REFERENCE for i in range(1, n + 1)]
    links += [(f"controller.v[{i}]", f"arm.v[{i}]") for i in range(1, n + 1)]
    for start, end in links:
        check(Capi.addConnection(f"loop.root.{start}", f"loop.root.{end}"), f"addConnection {start} -> {end}")
    check(Capi.setResultFile("loop", "cosimulation.csv"), "setResultFile")
    check(Capi.setStopTime("loop", STOP), "setStopTime")
    check(Capi.setFixedStepSize("loop.root", STEP), "setFixedStepSize")
    check(Capi.instantiate("loop"), "instantiate")
    check(Capi.initialize("loop"), "initialize")
    check(Capi.simulate("loop"), "simulate")
    check(Capi.terminate("loop"), "terminate")
    check(Capi.delete("loop"), "delete")

    with open("cosimulation.csv", newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    column = {name: i for i, name in enumerate(header)}
    late = 0.0
    for row in rows[1:]:
        if float(row[0]) >= STOP / 2:
            e = [float(row[column[f"loop.root.arm.q[{i}]"]]) - float(row[column[f"loop.root.trajectory.q_d[{i}]"]])
                 for i in range(1, n + 1)]
            late = max(late, math.sqrt(sum(x * x for x in e)))
    measured = "with" if "qddot[1]" in names else "without"
    print(f"{n} joints, the arm {measured} qddot, h = {STEP} s, {STOP} s")
    print(f"largest ||e|| over [{STOP / 2}, {STOP}] s: {late:.3e} rad")
    if expect_late is not None and not late <= expect_late:
        raise SystemExit(f"the largest error {late:.3e} rad is above {expect_late:.1e}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controller")
    parser.add_argument("arm")
    parser.add_argument("trajectory")
    parser.add_argument("--expect-late", type=float)
    arguments = parser.parse_args()
    main(arguments.controller, arguments.arm, arguments.trajectory, arguments.expect_late)
