"""The FMUs of an SSP file written by `package --system` (controller, arm,
trajectory) made into one FMU container with fmu-manipulation-toolbox, as a
user would: every connection of the file an internal link, every parameter
binding a start value, the torques, positions and desired positions exposed
as outputs (`v_1`, `q_1`, `q_d_1`, ...); the container then run by fmpy at
h = 1 ms to the file's stop time. Prints the largest ||e|| on [3, 6] s and
writes the torques after each step, one line per step.

    python3 tests/python/container_loop.py system.ssp torques.csv
"""
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu
from fmpy.ssp.ssd import read_ssd
from fmu_manipulation_toolbox.container import FMUContainer

H = 1e-3


def flat(name):
    """`q[1]` as a container port: `q_1`."""
    return name.replace("[", "_").replace("]", "")


def main(ssp, torques_path):
    ssd = read_ssd(ssp)
    folder = Path(tempfile.mkdtemp())
    try:
        with zipfile.ZipFile(ssp) as archive:
            archive.extractall(folder)
        sources = {c.name: Path(c.source).name for c in ssd.system.elements}
        for name in sources.values():
            shutil.copy(folder / "resources" / name, folder / name)
        container = FMUContainer("Loop", folder, fmi_version=2)
        for name in sources.values():
            container.get_fmu(name)
        for connection in ssd.system.connections:
            container.add_link(sources[connection.startElement], connection.startConnector,
                               sources[connection.endElement], connection.endConnector)
        for component in ssd.system.elements:
            for binding in component.parameterBindings:
                for values in binding.parameterValues:
                    for p in values.parameters:
                        container.add_start_value(sources[component.name], p.name, p.value)
        n = sum(1 for c in ssd.system.connections
                if c.startElement == "controller" and c.startConnector.startswith("v["))
        exposed = [("controller", "v"), ("arm", "q"), ("trajectory", "q_d")]
        for component, base in exposed:
            for i in range(1, n + 1):
                container.add_output(sources[component], f"{base}[{i}]", flat(f"{base}[{i}]"))
        container.make_fmu("Loop.fmu", step_size=H)
        result = simulate_fmu(str(folder / "Loop.fmu"), stop_time=6.0, step_size=H, output_interval=H,
                              output=[flat(f"{b}[{i}]") for _, b in exposed for i in range(1, n + 1)])
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    t = result["time"]
    error = np.sqrt(sum((result[f"q_{i}"] - result[f"q_d_{i}"]) ** 2 for i in range(1, n + 1)))
    print(f"container: {n} joints, {len(t)} rows")
    print(f"largest ||e|| on [3, 6] s: {error[t >= 3.0 - 1e-9].max():.6e}")
    with open(torques_path, "w") as out:
        for k in range(1, len(t)):
            out.write(",".join(repr(float(x)) for x in [t[k]] + [result[f"v_{i}"][k] for i in range(1, n + 1)]) + "\n")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
