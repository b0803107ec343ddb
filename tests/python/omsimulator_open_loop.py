"""One controller FMU alone in OMSimulator's C API, driven by an open-loop
input signal (tests/data/open_loop_2dof.csv): at each row but the last the inputs
are set, the model stepped to the next row's time, and the torques read. Writes one
line per step, the time after it and v[1..n]; prints what OMSimulator logged
and fails if any call was not ok.

    python3 tests/python/omsimulator_open_loop.py FMU SIGNAL.csv TORQUES.csv

FMU is the FMI 2.0 controller or the FMI 3.0 one of scalars (`package --fmi 3
--scalars N`). OMSimulator is found at $OMSIMULATOR, else
../shared/tools/omsimulator beside the repository.
"""
import csv
import os
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
OMS = Path(os.environ.get("OMSIMULATOR", HERE.parents[2] / "shared" / "tools" / "omsimulator"))
sys.path.insert(0, str(OMS / "lib"))
from OMSimulator import Capi  # noqa: E402


def checked(name, status):
    if status.name != "ok":
        raise SystemExit(f"OMSimulator: {name} returned {status.name}")


def main(fmu, signal_path, torques_path):
    with open(signal_path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], [[float(x) for x in row] for row in rows[1:]]
    n = sum(1 for name in header if name.startswith("q["))
    h = data[1][0] - data[0][0]
    with tempfile.TemporaryDirectory() as folder:
        Capi.setTempDirectory(folder)
        checked("newModel", Capi.newModel("m"))
        checked("addSystem", Capi.addSystem("m.root", 1))
        checked("addSubModel", Capi.addSubModel("m.root.controller", str(Path(fmu).resolve())))
        checked("setResultFile", Capi.setResultFile("m", ""))
        checked("setStopTime", Capi.setStopTime("m", data[-1][0]))
        checked("setFixedStepSize", Capi.setFixedStepSize("m.root", h))
        checked("instantiate", Capi.instantiate("m"))
        checked("initialize", Capi.initialize("m"))
        with open(torques_path, "w") as out:
            for row, following in zip(data, data[1:]):
                for name, value in zip(header[1:], row[1:]):
                    checked(f"setReal {name}", Capi.setReal(f"m.root.controller.{name}", value))
                checked(f"stepUntil {following[0]}", Capi.stepUntil("m", following[0]))
                torques = []
                for i in range(1, n + 1):
                    value, status = Capi.getReal(f"m.root.controller.v[{i}]")
                    checked(f"getReal v[{i}]", status)
                    torques.append(value)
                out.write(",".join(repr(x) for x in [following[0], *torques]) + "\n")
        checked("terminate", Capi.terminate("m"))
        checked("delete", Capi.delete("m"))
    print(f"OMSimulator: {len(data) - 1} steps of {Path(fmu).name}, {n} joints, every call ok")


if __name__ == "__main__":
    main(*sys.argv[1:4])
