"""What a campaign's Dask workers run: batches of runs, each through the
tool's `worker` process of the Dask worker (started on its first run and kept
for the next ones), or through a `simulate --json` process of its own."""
import json
import os
import subprocess
import tempfile
import time


def tool_json(tool, *arguments):
    done = subprocess.run([tool, *arguments], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip() or f"{tool} exited with {done.returncode}")
    return json.loads(done.stdout)


_CONTROLLERS = {}
_WORKERS = {}


def controller_path(fmu_bytes):
    """The campaign's controller FMU written once per worker process."""
    key = hash(fmu_bytes)
    if key not in _CONTROLLERS:
        path = os.path.join(tempfile.mkdtemp(prefix="campaign-"), "controller.fmu")
        with open(path, "wb") as f:
            f.write(fmu_bytes)
        _CONTROLLERS[key] = path
    return _CONTROLLERS[key]


def tool_worker(tool, fmu, fmi):
    """The tool's `worker` process of this Dask worker, started on its first
    run and kept for the next ones (a new one if it has ended)."""
    key = (tool, fmu, fmi)
    process = _WORKERS.get(key)
    if process is None or process.poll() is not None:
        process = subprocess.Popen([tool, "worker", "--fmu", fmu, "--fmi", fmi], stdin=subprocess.PIPE,
                                   stdout=subprocess.PIPE, text=True, bufsize=1)
        _WORKERS[key] = process
    return process


def through_worker(tool, fmu, fmi, scenario):
    process = tool_worker(tool, fmu, fmi)
    process.stdin.write(json.dumps(scenario) + "\n")
    process.stdin.flush()
    line = process.stdout.readline()
    if not line:
        raise RuntimeError(f"{tool} worker ended with {process.wait()}")
    return json.loads(line)


def through_process(tool, fmu, fmi, scenario):
    """One `simulate --json` process, its scenario in a file of its own."""
    with tempfile.TemporaryDirectory(prefix="campaign-run-") as folder:
        path = os.path.join(folder, "run.json")
        with open(path, "w") as f:
            json.dump(scenario, f)
        return tool_json(tool, "simulate", "--scenario", path, "--json", "--fmi", fmi, "--fmu", fmu)


def figures_of(result, success):
    """A row's status and figures from the tool's JSON object of a run."""
    if result["status"] != "ok":
        return {"status": "error", "error": result["error"]}
    summary = result["summary"]
    settle = dict((f"{t:g}", s) for t, s in summary["settling"])
    row = {"status": "ok", "error": "", "late_error": result["late_error"], "final_error": summary["final_error"],
           "max_torque_step": summary["max_torque_step"], "total_variation": summary["total_variation"],
           "settle_1e-3": settle.get("0.001"),
           "warnings": "; ".join(line for line in result.get("log", []) if ": Warning [" in line)}
    if not result["late_error"] <= success:
        row["status"] = "failed"
        row["error"] = f"max ||e|| over the second half {result['late_error']:.3e} above {success:g}"
    return row


def run_batch(tool, fmu_bytes, runs, success, fmi, per_run_process):
    """A batch of runs, each a (scenario, spec) pair, through the tool's
    worker process (or a process per run); never raising: a failure is a row
    with its message."""
    fmu = controller_path(fmu_bytes)
    through = through_process if per_run_process else through_worker
    rows = []
    for scenario, spec in runs:
        row = dict(spec, loop_seconds=0.0)
        start = time.perf_counter()
        try:
            result = through(tool, fmu, fmi, scenario)
            row.update(figures_of(result, success), loop_seconds=result.get("loop_seconds", 0.0))
        except Exception as error:  # recorded, never dropped
            row["status"], row["error"] = "error", f"{type(error).__name__}: {error}"
        row["seconds"] = time.perf_counter() - start
        rows.append(row)
    return rows
