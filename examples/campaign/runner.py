"""Monte Carlo robustness campaign of FiniteTimeController.fmu over a family of
arms, on a Dask cluster (a LocalCluster by default).

    python3 examples/campaign/runner.py examples/campaign/campaign.toml \\
        --fmu out/FiniteTimeController.fmu --out target/campaign \\
        [--workers 2 | --scheduler tcp://host:8786] [--require-success]

Each run is reproducible from its seed (campaign seed + run index). Results are
appended to OUT/results.csv as they arrive, a failed run is recorded with its
error, and a restart skips the runs already in the file. At the end OUT holds
summary.json and distributions.png.
"""
import argparse
import csv
import hashlib
import math
import os
import random
import sys
import tempfile
import time
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from arm import Arm, reference  # noqa: E402
from campaign_report import number, write_report  # noqa: E402

PARAMETERS = ["mass_scale", "length_scale", "rotor_scale", "payload", "disturbance_amplitude",
              "disturbance_growth_power", "initial_error_1", "initial_error_2", "step_size", "hold"]
METRICS = ["settle_1e-3", "settle_1e-4", "final_error", "late_error", "total_variation", "peak_torque", "seconds"]
COLUMNS = ["run", "seed", "status", "error"] + PARAMETERS + METRICS


def draw(campaign, run):
    """The values of run `run`, from its own seed."""
    seed = campaign["campaign"]["seed"] + run
    rng = random.Random(seed)
    ranges, choices = campaign["ranges"], campaign["choices"]
    spec = {"run": run, "seed": seed}
    for name in ["mass_scale", "length_scale", "rotor_scale", "payload", "disturbance_amplitude", "disturbance_growth_power"]:
        spec[name] = rng.uniform(*ranges[name])
    spec["initial_error_1"] = rng.uniform(*ranges["initial_error"])
    spec["initial_error_2"] = rng.uniform(*ranges["initial_error"])
    spec["step_size"] = rng.choice(choices["step_size"])
    spec["hold"] = rng.choice(choices["hold"])
    return spec


_LOADED = {}


def load(fmu_bytes):
    """Unpacks the FMU once per worker process; returns (description, folder)."""
    from fmpy import extract, read_model_description

    key = hashlib.sha256(fmu_bytes).hexdigest()
    if key not in _LOADED:
        path = os.path.join(tempfile.mkdtemp(prefix="campaign-"), "controller.fmu")
        with open(path, "wb") as f:
            f.write(fmu_bytes)
        _LOADED[key] = (read_model_description(path), extract(path))
    return _LOADED[key]


def settling(times, errors, threshold):
    """The time after which the error stays at or below `threshold`, or None."""
    for k in range(len(errors) - 1, -1, -1):
        if errors[k] > threshold:
            return times[k + 1] if k + 1 < len(times) else None
    return times[0]


def cosimulate(fmu_bytes, spec, controller, duration, messages):
    from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    def logger(environment, instance, status, category, message):
        messages.append(message.decode(errors="replace"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory

    md, folder = load(fmu_bytes)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    arm = Arm(m1=2.0 * spec["mass_scale"], m2=1.0 * spec["mass_scale"], l1=1.0 * spec["length_scale"],
              l2=0.8 * spec["length_scale"], rotor=0.5 * spec["rotor_scale"], payload=spec["payload"],
              disturbance_amplitude=spec["disturbance_amplitude"],
              disturbance_growth_power=spec["disturbance_growth_power"])
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=f"run{spec['run']}")
    fmu.instantiate(callbacks=callbacks)
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr[name] for name in controller], list(controller.values()))
        # The Python arm's q'' is taken under the torque acting from t on.
        fmu.setInteger([vr["acceleration_timing"]], [0])
        fmu.exitInitializationMode()
        inputs = [vr[f"{b}[{i}]"] for b in ("q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot") for i in (1, 2)]
        v_ref = [vr["v[1]"], vr["v[2]"]]
        h = spec["step_size"]
        steps = int(round(duration / h))
        first_order = spec["hold"] == "first-order"
        q0 = reference(0.0)[0]
        q, dq = [q0[0] + spec["initial_error_1"], q0[1] + spec["initial_error_2"]], [0.0, 0.0]
        v = fmu.getReal(v_ref)
        times, errors, variation, peak = [0.0], [math.hypot(q[0] - q0[0], q[1] - q0[1])], 0.0, 0.0
        for k in range(steps):
            t = k * h
            ddq = arm.acceleration(t, q, dq, v)
            qd = reference(t)
            fmu.setReal(inputs, q + dq + ddq + qd[0] + qd[1] + qd[2] + qd[3])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            v_next = fmu.getReal(v_ref)
            rate = fmu.getRealOutputDerivatives(v_ref, [1, 1]) if first_order else [0.0, 0.0]
            q, dq = arm.step(t, h, q, dq, v, rate)
            if not all(math.isfinite(x) for x in q + dq):
                raise RuntimeError(f"the arm diverged at t = {t:.4f}")
            variation += abs(v_next[0] - v[0]) + abs(v_next[1] - v[1])
            v = v_next
            peak = max(peak, abs(v[0]), abs(v[1]))
            target = reference(t + h)[0]
            times.append(t + h)
            errors.append(math.hypot(q[0] - target[0], q[1] - target[1]))
        fmu.terminate()
    finally:
        fmu.freeInstance()
    late = max(e for (t, e) in zip(times, errors) if t >= duration - 2.0)
    return {"settle_1e-3": settling(times, errors, 1e-3), "settle_1e-4": settling(times, errors, 1e-4),
            "final_error": errors[-1], "late_error": late, "total_variation": variation, "peak_torque": peak}


def run_one(fmu_bytes, spec, controller, duration, final_error):
    """One run, never raising: a failure is a row with its error."""
    start = time.perf_counter()
    row = dict(spec, status="ok", error="")
    messages = []
    try:
        row.update(cosimulate(fmu_bytes, spec, controller, duration, messages))
        if not row["final_error"] <= final_error:
            row["status"] = "failed"
            row["error"] = f"final error {row['final_error']:.3e} above {final_error:g}"
    except Exception as error:  # recorded, never dropped
        said = f" ({messages[-1]})" if messages else ""
        row["status"], row["error"] = "error", f"{type(error).__name__}: {error}{said}"
    row["seconds"] = time.perf_counter() - start
    return row


def done_runs(path):
    if not os.path.exists(path):
        return set()
    with open(path, newline="") as f:
        return {int(row["run"]) for row in csv.DictReader(f)}


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def summarize(rows, wall_seconds, new_runs, workers):
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    settle = [(number(r["settle_1e-3"]), r) for r in rows if r["status"] != "error"]
    never = [r for (s, r) in settle if s is None]
    worst_settle = max((s for (s, _) in settle if s is not None), default=None)
    finals = [(number(r["final_error"]), r) for r in rows if r["status"] != "error"]
    worst_final, worst_final_row = max(finals, key=lambda x: x[0], default=(None, None))
    return {
        "runs": len(rows),
        "ok": len(ok),
        "failed": len([r for r in failed if r["status"] == "failed"]),
        "errors": len([r for r in failed if r["status"] == "error"]),
        "workers": workers,
        "new_runs": new_runs,
        "wall_seconds": wall_seconds,
        "runs_per_second": new_runs / wall_seconds if wall_seconds > 0 and new_runs else None,
        "worst_settle_1e-3": worst_settle,
        "never_below_1e-3": len(never),
        "worst_final_error": worst_final,
        "worst_final_error_run": worst_final_row["run"] if worst_final_row else None,
        "failure_cases": [{k: r[k] for k in ["run", "seed", "status", "error"] + PARAMETERS} for r in failed],
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("campaign")
    parser.add_argument("--fmu", default="out/FiniteTimeController.fmu")
    parser.add_argument("--out", default="target/campaign")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (one thread each)")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler, instead of a LocalCluster")
    parser.add_argument("--require-success", action="store_true", help="exit 1 unless every run succeeded")
    args = parser.parse_args()

    from dask.distributed import Client, LocalCluster, as_completed

    with open(args.campaign, "rb") as f:
        campaign = tomllib.load(f)
    with open(args.fmu, "rb") as f:
        fmu_bytes = f.read()
    os.makedirs(args.out, exist_ok=True)
    results = os.path.join(args.out, "results.csv")
    done = done_runs(results)
    todo = [draw(campaign, run) for run in range(campaign["campaign"]["runs"]) if run not in done]
    print(f"{len(done)} runs already done, {len(todo)} to run")

    cluster = None if args.scheduler else LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(args.scheduler or cluster)
    workers = len(client.scheduler_info()["workers"])
    start = time.perf_counter()
    try:
        # Remote workers get the arm model and the FMU from here: no shared disk needed.
        client.upload_file(os.path.join(os.path.dirname(os.path.abspath(__file__)), "arm.py"))
        shared_fmu = client.scatter(fmu_bytes, broadcast=True)
        settings = (campaign["controller"], campaign["campaign"]["duration"], campaign["campaign"]["final_error"])
        futures = {client.submit(run_one, shared_fmu, spec, *settings, pure=False): spec for spec in todo}
        new_file = not os.path.exists(results)
        with open(results, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
            if new_file:
                writer.writeheader()
            for future in as_completed(futures):
                try:
                    row = future.result()
                except Exception as error:  # the worker itself failed
                    row = dict(futures[future], status="error", error=f"{type(error).__name__}: {error}")
                writer.writerow(row)
                f.flush()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - start

    rows = read_rows(results)
    summary = summarize(rows, wall, len(todo), workers)
    print(write_report(args.out, rows, summary, "final_error", "final ||e||", ".2f"))
    if summary["worst_final_error"] is not None:
        print(f"worst time to ||e|| <= 1e-3: {summary['worst_settle_1e-3']} s ({summary['never_below_1e-3']} never); "
              f"worst final ||e||: {summary['worst_final_error']:.3e} (run {summary['worst_final_error_run']})")
    for case in summary["failure_cases"][:10]:
        print(f"  run {case['run']} (seed {case['seed']}): {case['status']}: {case['error']}")
    if args.require_success and summary["ok"] != summary["runs"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
