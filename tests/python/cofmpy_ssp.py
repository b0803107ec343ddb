"""The FMUs of an SSP file written by `package --system`, coupled by cofmpy
(cofmupy's Coordinator) as its users configure it: one JSON-like
configuration naming each FMU, its start values and every connection, the
default master (Jacobi, not iterative), h = 1 ms. cofmpy reads no SSP file,
so the configuration is written from the file's connections and parameter
bindings. cofmpy sets every start value with fmi2SetReal, so only the Real
bindings go into it; the others must equal the FMU's start values, which is
checked. Prints the order cofmpy steps the FMUs in, the largest ||e|| on
[3, 6] s, the largest torque step (over the run and after the first 10 ms)
and the largest ||q(t) - q_d(t + h)|| on [3, 6] s, against the reference
cofmpy hands the controller.

    python3 tests/python/cofmpy_ssp.py system.ssp
"""
import shutil
import sys
import tempfile
import zipfile

import numpy as np
from cofmupy import Coordinator
from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd

H = 1e-3
STOP = 6.0


def configuration(ssd, folder):
    fmus = []
    for component in ssd.system.elements:
        declared = {
            v.name: v.start for v in read_model_description(f"{folder}/{component.source}").modelVariables
        }
        start = {}
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    if p.type == "Real":
                        start[p.name] = float(p.value)
                    else:
                        assert str(p.value) == str(declared[p.name]), (
                            f"{component.name}.{p.name} = {p.value} cannot be set through cofmpy "
                            f"(start value {declared[p.name]})"
                        )
        fmus.append(
            {"id": component.name, "path": f"{folder}/{component.source}", "initialization": start}
        )
    connections = [
        {
            "source": {"type": "fmu", "id": c.startElement, "variable": c.startConnector},
            "target": {"type": "fmu", "id": c.endElement, "variable": c.endConnector},
        }
        for c in ssd.system.connections
    ]
    return {"fmus": fmus, "connections": connections, "cosim_method": "jacobi"}


def main(path):
    ssd = read_ssd(path)
    folder = tempfile.mkdtemp()
    try:
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder)
        coordinator = Coordinator()
        coordinator.start(configuration(ssd, folder))
        print(f"cofmpy's order: {coordinator.master.sequence_order}")
        coordinator.run_simulation(H, STOP)
        results = coordinator.get_results()
    finally:
        shutil.rmtree(folder)
    n = sum(1 for key in results if key[0] == "arm" and key[1].startswith("q["))
    # Each row holds the outputs after a step, at the time it started.
    t = np.array(results["time"]) + H
    column = lambda fmu, name: np.array(results[(fmu, name)])
    error = np.sqrt(
        sum((column("arm", f"q[{i}]") - column("trajectory", f"q_d[{i}]")) ** 2 for i in range(1, n + 1))
    )
    torque = np.array([column("controller", f"v[{i}]") for i in range(1, n + 1)])
    print(f"joints: {n}, steps: {len(t)}")
    print(f"largest ||e|| on [3, 6] s: {error[t >= 3.0 - 1e-9].max():.6e}")
    steps = np.abs(np.diff(torque, axis=1)).max(axis=0)
    print(f"largest torque step: {steps.max():.6e}")
    print(f"largest torque step after 10 ms: {steps[t[1:] > 0.01 + 1e-9].max():.6e}")
    # cofmpy steps the trajectory FMU before the loop of arm and controller
    # (its order), so the controller stepping from t is handed q_d(t + h).
    ahead = np.sqrt(
        sum(
            (column("arm", f"q[{i}]")[:-1] - column("trajectory", f"q_d[{i}]")[1:]) ** 2
            for i in range(1, n + 1)
        )
    )
    print(f"largest ||q(t) - q_d(t + h)|| on [3, 6] s: {ahead[t[:-1] >= 3.0 - 1e-9].max():.6e}")


if __name__ == "__main__":
    main(sys.argv[1])
