"""Runs an SSP file written by `finite-time-controller package --system` in
OMSimulator's Python API (3.x: `from OMSimulator import SSP`), at the
communication step and to the stop time the file gives, then prints the
largest tracking error over the second half and the final one per joint.

    PYTHONPATH=path/to/omsimulator/lib python3 simulate_ssp_omsimulator.py two_link_sines.ssp [--expect-late BOUND]

The results go to the file's name with `_res.csv`. With --expect-late, the
script fails when the largest error over the second half is above BOUND.
"""
import argparse
import csv
import math
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from OMSimulator import SSP

SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
OMS = "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}"


def experiment(path):
    """The stop time and the communication step the file asks for."""
    with zipfile.ZipFile(path) as archive:
        root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    stop = float(root.find(f"{SSD}DefaultExperiment").get("stopTime"))
    step = float(root.find(f".//{OMS}FixedStepMaster").get("stepSize"))
    return stop, step


def joints(header, component, base):
    return [header.index(name) for name in header if name.startswith(f"root.{component}.{base}[")]


def main(path, expect_late):
    path = Path(path).resolve()
    stop, step = experiment(path)
    result = path.with_name(path.stem + "_res.csv")
    model = SSP(str(path), temp_dir="omsimulator-temp").instantiate()
    model.setResultFile(str(result))
    model.setStopTime(stop)
    model.setFixedStepSize(step)
    model.initialize()
    model.simulate()
    model.terminate()
    model.delete()

    with open(result, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], [[float(x) for x in row] for row in rows[1:]]
    q, q_d = joints(header, "arm", "q"), joints(header, "trajectory", "q_d")
    late = max(
        math.sqrt(sum((row[a] - row[b]) ** 2 for a, b in zip(q, q_d)))
        for row in rows if row[0] >= stop / 2
    )
    print(f"{path.name}: {len(q)} joints, h = {step} s, {stop} s")
    print(f"largest ||e|| over [{stop / 2}, {stop}] s: {late:.3e} rad")
    for i, (a, b) in enumerate(zip(q, q_d), start=1):
        print(f"e[{i}] at {stop} s = {rows[-1][a] - rows[-1][b]:.3e} rad")
    print(f"results in {result}")
    if expect_late is not None and not late <= expect_late:
        raise SystemExit(f"the largest error {late:.3e} rad is above {expect_late:.1e}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ssp")
    parser.add_argument("--expect-late", type=float)
    arguments = parser.parse_args()
    main(arguments.ssp, arguments.expect_late)
