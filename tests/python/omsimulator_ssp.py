"""An SSP file written by `package --system` run by OpenModelica's OMSimulator
as a user would run it: by its command line (the file's step and stop time
given, as its command line needs them) or by its Python API (the manual's
example script, which opens the file with `SSP`, instantiates and simulates it). Prints what OMSimulator logged (its
count of warnings and errors) and the loop's figures, and writes the torques
after each step: the time, then v[1..n].

    python3 tests/python/omsimulator_ssp.py cli|api system.ssp torques.csv STOP STEP

OMSimulator is found at $OMSIMULATOR, else ../shared/tools/omsimulator beside
the repository.
"""
import csv
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
OMS = Path(os.environ.get("OMSIMULATOR", HERE.parents[2] / "shared" / "tools" / "omsimulator"))


def run_command_line(ssp, result, stop, step):
    command = [
        str(OMS / "bin" / "OMSimulator"), str(ssp), "--mode=cs",
        f"--stopTime={stop}", f"--stepSize={step}", f"--resultFile={result}",
    ]
    done = subprocess.run(command, capture_output=True, text=True, cwd=result.parent)
    log = done.stdout + done.stderr
    if done.returncode != 0:
        raise SystemExit(f"OMSimulator exited with {done.returncode}:\n{log}")
    return log


def run_python_api(ssp, result, stop, step):
    """The manual's example, examples/openmodelica/simulate_ssp_omsimulator.py,
    as written (it takes the step and stop time from the file); its result
    file is moved to `result`."""
    example = HERE.parents[1] / "examples" / "openmodelica" / "simulate_ssp_omsimulator.py"
    environment = dict(os.environ, PYTHONPATH=str(OMS / "lib"))
    done = subprocess.run([sys.executable, str(example), str(ssp)], capture_output=True,
                          text=True, cwd=result.parent, env=environment)
    log = done.stdout + done.stderr
    if done.returncode != 0:
        raise SystemExit(f"{example.name} exited with {done.returncode}:\n{log}")
    ssp.with_name(ssp.stem + "_res.csv").replace(result)
    return log


def signal(header, component, base):
    """The columns of `component.base[1..n]`, whatever the prefix of the
    model's name."""
    pattern = re.compile(rf"(^|\.){component}\.{re.escape(base)}\[(\d+)\]$")
    found = sorted((int(m.group(2)), i) for i, name in enumerate(header) if (m := pattern.search(name)))
    if not found:
        raise SystemExit(f"the result file has no {component}.{base}[i]")
    return [i for _, i in found]


def main(mode, ssp, torques_path, stop, step):
    ssp, torques_path = Path(ssp).resolve(), Path(torques_path).resolve()
    with tempfile.TemporaryDirectory() as folder:
        result = Path(folder) / "result.csv"
        run = run_command_line if mode == "cli" else run_python_api
        log = run(ssp, result, float(stop), float(step))
        with open(result, newline="") as f:
            rows = list(csv.reader(f))
    print(log.strip())
    header, rows = rows[0], rows[1:]
    v, q, q_d = (signal(header, c, b) for c, b in (("controller", "v"), ("arm", "q"), ("trajectory", "q_d")))
    # OMSimulator writes each communication point twice; the last row of a time is kept.
    by_time = {}
    for row in rows:
        by_time[float(row[0])] = [float(x) for x in row]
    times = sorted(by_time)
    late_error, largest_step, previous = 0.0, 0.0, None
    with open(torques_path, "w") as out:
        for t in times:
            row = by_time[t]
            torque = [row[i] for i in v]
            if t > 0:
                out.write(",".join(repr(x) for x in [t, *torque]) + "\n")
            if previous is not None and t > 0.01:
                largest_step = max(largest_step, max(abs(a - b) for a, b in zip(torque, previous)))
            previous = torque
            if t >= 3.0 - 1e-9:
                late_error = max(late_error, math.sqrt(sum((row[a] - row[b]) ** 2 for a, b in zip(q, q_d))))
    print(f"OMSimulator ({mode}): {len(times)} points, {len(v)} joints")
    print(f"largest ||e|| on [3, 6] s: {late_error:.6e}")
    print(f"largest torque step: {largest_step:.6e}")


if __name__ == "__main__":
    main(*sys.argv[1:6])
