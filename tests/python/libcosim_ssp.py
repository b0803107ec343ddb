"""An SSP file written by `package --system` run by libcosim (the Open
Simulation Platform's master, through libcosimpy) as a user would: the file
loaded with from_ssp_file (libcosim applies the components' parameter
bindings itself), stepped at h = 1 ms in its fixed-step (Jacobi) algorithm,
the torques read with a last-value observer after each step. Writes one line
per step: the time after it, then v[1..n].

    python3 tests/python/libcosim_ssp.py system.ssp torques.csv STEPS
"""
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

H_NS = 1_000_000


def main(path, torques_path, steps):
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(ssp_path=path, step_size=H_NS)
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    controller = slaves["controller"]
    variables = {v.name.decode(): v.reference for v in execution.slave_variables(controller)}
    n = sum(1 for name in variables if name.startswith("v[") and name.endswith("]"))
    torques = [variables[f"v[{i}]"] for i in range(1, n + 1)]
    with open(torques_path, "w") as out:
        for k in range(steps):
            if not execution.step():
                raise RuntimeError(f"libcosim: the step from t = {k * H_NS * 1e-9} failed")
            v = observer.last_real_values(controller, torques)
            out.write(",".join(repr(x) for x in [(k + 1) * H_NS * 1e-9, *v]) + "\n")
    timing = observer.last_integer_values(controller, [variables["acceleration_timing"]])
    print(f"libcosim: {len(slaves)} components, {steps} steps, acceleration_timing = {timing[0]}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
