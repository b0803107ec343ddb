"""Couples FiniteTimeController.fmu (2 joints) with ArmAndReference.fmu (the
Modelica arm of TwoLinkArm.mo, exported by export_arm.mos) in OMSimulator's
Python API, 6 s at 1 ms communication steps, and writes the results to
cosimulation.mat.

    omc export_arm.mos
    python3 cosimulate_omsimulator.py path/to/FiniteTimeController.fmu ArmAndReference.fmu
"""
import sys

from OMSimulator import OMSimulator

MOTION = ("q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot")


def main(controller_fmu, arm_fmu):
    oms = OMSimulator()
    oms.setTempDirectory("./omsimulator-temp")
    oms.newModel("loop")
    # A weakly coupled (co-simulation) system: each FMU steps on its own.
    oms.addSystem("loop.root", oms.system_wc)
    oms.addSubModel("loop.root.controller", controller_fmu)
    oms.addSubModel("loop.root.arm", arm_fmu)
    for name in MOTION:
        for i in (1, 2):
            oms.addConnection(f"loop.root.arm.{name}[{i}]", f"loop.root.controller.{name}[{i}]")
    for i in (1, 2):
        oms.addConnection(f"loop.root.controller.v[{i}]", f"loop.root.arm.v[{i}]")
    oms.setResultFile("loop", "cosimulation.mat")
    oms.setStopTime("loop", 6.0)
    oms.setFixedStepSize("loop.root", 1e-3)
    oms.instantiate("loop")
    oms.initialize("loop")
    oms.simulate("loop")
    for i in (1, 2):
        q, _ = oms.getReal(f"loop.root.arm.q[{i}]")
        q_d, _ = oms.getReal(f"loop.root.arm.q_d[{i}]")
        print(f"e[{i}](6 s) = {q - q_d:.3e} rad")
    oms.terminate("loop")
    oms.delete("loop")


if __name__ == "__main__":
    main(*sys.argv[1:3])
