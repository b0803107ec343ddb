"""The FMI 3.0 controller alone in OMSimulator's C API, a few steps: prints
what OMSimulator logged and each call's status, to show what it makes of the
FMU's array variables.

    python3 tests/python/omsimulator_fmi3.py FiniteTimeController3.fmu

OMSimulator is found at $OMSIMULATOR, else ../shared/tools/omsimulator beside
the repository.
"""
import os
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
OMS = Path(os.environ.get("OMSIMULATOR", HERE.parents[2] / "shared" / "tools" / "omsimulator"))
sys.path.insert(0, str(OMS / "lib"))
from OMSimulator import Capi  # noqa: E402


def main(fmu):
    with tempfile.TemporaryDirectory() as folder:
        Capi.setTempDirectory(folder)
        Capi.newModel("m")
        Capi.addSystem("m.root", 1)
        calls = [
            ("addSubModel", lambda: Capi.addSubModel("m.root.controller", str(Path(fmu).resolve()))),
            ("setResultFile", lambda: Capi.setResultFile("m", str(Path(folder) / "r.csv"))),
            ("setStopTime", lambda: Capi.setStopTime("m", 0.003)),
            ("setFixedStepSize", lambda: Capi.setFixedStepSize("m.root", 1e-3)),
            ("instantiate", lambda: Capi.instantiate("m")),
            ("initialize", lambda: Capi.initialize("m")),
            ("simulate", lambda: Capi.simulate("m")),
            ("terminate", lambda: Capi.terminate("m")),
            ("delete", lambda: Capi.delete("m")),
        ]
        for name, call in calls:
            print(f"{name}: {call().name}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
