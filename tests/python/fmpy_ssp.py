"""An SSP file written by `package --system` run by fmpy's own SSP runner, as a
user would: read_ssd (which validates SystemStructure.ssd against the SSP 1.0
schema), simulate_ssp at h = 1 ms. simulate_ssp does not apply the file's
parameter bindings, so the components' inline parameter sets are handed to it
with their names qualified as component.variable. fmpy validates each FMU of
the file first. Prints the largest ||e|| on [3, 6] s and
the largest torque step.

    python3 tests/python/fmpy_ssp.py system.ssp [torques.csv]

With a second argument, writes the torques after each step, one line per
step (the time after it, then v[1..n]).
"""
import shutil
import sys
import tempfile
import zipfile

import numpy as np
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd
from fmpy.validation import validate_fmu

H = 1e-3


def main(path, torques_path=None):
    ssd = read_ssd(path)
    print(f"read_ssd: {ssd.name}, schema valid")
    folder = tempfile.mkdtemp()
    try:
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder)
        for component in ssd.system.elements:
            problems = validate_fmu(f"{folder}/{component.source}")
            assert not problems, f"fmpy.validate_fmu: {component.name}: {problems}"
            print(f"fmpy.validate_fmu ({component.name}): no problems")
    finally:
        shutil.rmtree(folder)
    parameters = ParameterSet(name="bindings")
    for component in ssd.system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    qualified = Parameter(name=f"{component.name}.{p.name}")
                    qualified.type, qualified.value = p.type, p.value
                    parameters.parameters.append(qualified)
    print(f"parameters bound: {len(parameters.parameters)}")
    stop = 6.0
    result = simulate_ssp(path, stop_time=stop, step_size=H, parameter_set=parameters)
    n = sum(1 for name in result.dtype.names if name.startswith("arm.q["))
    # A row holds the connectors after the step that starts at its time.
    t = result["time"] + H
    error = np.sqrt(
        sum((result[f"arm.q[{i}]"] - result[f"trajectory.q_d[{i}]"]) ** 2 for i in range(1, n + 1))
    )
    torque = np.array([result[f"controller.v[{i}]"] for i in range(1, n + 1)])
    print(f"joints: {n}, steps: {len(result)}")
    print(f"largest ||e|| on [3, 6] s: {error[t >= 3.0 - 1e-9].max():.6e}")
    print(f"largest torque step: {np.abs(np.diff(torque, axis=1)).max():.6e}")
    if torques_path:
        with open(torques_path, "w") as out:
            for k in range(len(t)):
                out.write(",".join(repr(float(x)) for x in [t[k], *torque[:, k]]) + "\n")


if __name__ == "__main__":
    main(*sys.argv[1:3])
