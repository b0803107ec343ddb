"""Runs an SSP file written by `finite-time-controller package --system` in
OMSimulator's Python API at 1 ms communication steps to the file's stop time,
prints the final tracking error per joint and writes the results next to the
file. Untested here (OpenModelica does not install on the machines this
project runs on); the same file runs in fmpy and libcosim in CI.

    python3 simulate_ssp_omsimulator.py two_link_sines.ssp
"""
import sys
from pathlib import Path

from OMSimulator import OMSimulator

OK = 0  # oms_status_ok


def main(ssp):
    oms = OMSimulator()
    oms.setTempDirectory("./omsimulator-temp")
    model, status = oms.importFile(ssp)
    if status != OK:
        raise SystemExit(f"OMSimulator could not import {ssp}")
    root = f"{model}.root"
    oms.setResultFile(model, str(Path(ssp).with_suffix(".mat")))
    oms.setFixedStepSize(root, 1e-3)
    oms.instantiate(model)
    oms.initialize(model)
    oms.simulate(model)
    joint = 1
    while True:
        q, status = oms.getReal(f"{root}.arm.q[{joint}]")
        if status != OK:
            break
        q_d, _ = oms.getReal(f"{root}.trajectory.q_d[{joint}]")
        print(f"e[{joint}] at the end = {q - q_d:.3e} rad")
        joint += 1
    oms.terminate(model)
    oms.delete(model)


if __name__ == "__main__":
    main(sys.argv[1])
