"""A robustness campaign over a scenario file's arm, on a Dask cluster: every
run is the scenario with the true arm's masses, the disturbance and the
initial error drawn from the run's seed, the nominal model and the declared
bounds fixed for the campaign. Each run is the pair of FMUs under the Rust
master, through the tool (`simulate --json`): a scenario in, one JSON
object out.

    python3 examples/campaign/scenario_campaign.py examples/campaign/two_link.toml \\
        --out target/scenario-campaign [--workers 2 | --scheduler tcp://host:8786] \\
        [--tool finite-time-controller] [--scenario BASE] [--cross-check 5] [--require-success] \\
        [--fmi 3]

The campaign file names the base scenario (any arm kind a scenario file
takes, URDF arms included) and the ranges:

    [campaign]
    scenario = "two_link_base.toml"   # relative to the campaign file
    runs = 400
    seed = 2026
    success = 1e-3        # a run succeeds when max ||e|| over its second half is at most this
    [vary]                # uniform in [low, high]
    mass_scale = [0.8, 1.2]        # each body's mass and inertias, drawn body by body
    payload = [0.0, 0.5]           # kg on the last body (at the tip, or the base's [arm] payload_at)
    disturbance_gain = [0.0, 2.0]  # the scenario's disturbance amplitudes times this
    initial_error = [-0.1, 0.1]    # added to each joint's initial position, rad

The bounds the controller is given hold for the whole family: those the tool
samples for the base arm (`bounds --scenario`, without the payload and with
the largest), the eigenvalue bounds widened by the mass range, `c3, c4, c5`
and the disturbance terms scaled by its largest factors. Each run's scenario is kept (OUT/scenarios/) so that any run
can be repeated with `simulate --scenario`. Results go to OUT/results.csv as
they arrive; a failed run is recorded with the FMU's message; a restart skips
the runs in the file. At the end OUT holds summary.json, distributions.png and
worst.md (the 10 worst runs, with the command that repeats each). With
--cross-check K, K of the runs are repeated through fmpy (the SSP file of the
run, its three FMUs coupled by fmpy in Jacobi order) and must agree. With
--fmi 3 every run goes through the FMI 3.0 controller FMU (its n set to the
arm's joints); the cross-check's SSP file keeps the FMI 2.0 one, whose torques
are the same.

Workers on other machines need the tool on their PATH (or at --tool) and the
URDF files at the paths the base scenario gives.
"""
import argparse
import csv
import json
import os
import random
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from campaign_report import number, write_report

PARAMETERS = ["disturbance_gain", "mass_scales", "payload", "initial_error"]
METRICS = ["late_error", "final_error", "settle_1e-3", "max_torque_step", "total_variation", "seconds"]
COLUMNS = ["run", "seed", "status", "error"] + PARAMETERS + METRICS
# The Rust master and fmpy couple the same FMUs; their figures part only by
# the last bits of fmpy's reference, computed in Python.
CROSS_CHECK_TOLERANCE = 1e-10


def load_scenario(path):
    with open(path, "rb") as f:
        return tomllib.load(f) if path.suffix == ".toml" else json.load(f)


def tool_json(tool, *arguments):
    done = subprocess.run([tool, *arguments], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip() or f"{tool} exited with {done.returncode}")
    return json.loads(done.stdout)


def family_base(scenario_path, campaign, tool):
    """The base scenario with its file paths made absolute and the family's
    bounds in [controller]."""
    base = load_scenario(scenario_path)
    arm = base.setdefault("arm", {})
    if "file" in arm:
        arm["file"] = str((scenario_path.parent / arm["file"]).resolve())
    trajectory = base.get("trajectory", {})
    if "file" in trajectory:
        trajectory["file"] = str((scenario_path.parent / trajectory["file"]).resolve())
    vary = campaign["vary"]
    sampled = tool_json(tool, "bounds", "--scenario", str(scenario_path), "--json")
    heaviest = vary.get("payload", [0.0, 0.0])[1]
    if heaviest > 0.0:
        # The payload lowers the eigenvalues of M^-1: the bounds hold over both ends.
        with tempfile.TemporaryDirectory() as folder:
            loaded = dict(base, arm=dict(arm, payload=heaviest))
            path = os.path.join(folder, "heaviest.json")
            with open(path, "w") as f:
                json.dump(loaded, f)
            carrying = tool_json(tool, "bounds", "--scenario", path, "--json")
        sampled = {key: (min if key == "lambda_min_invM" else max)(sampled[key], carrying[key]) for key in sampled}
    low, high = vary.get("mass_scale", [1.0, 1.0])
    gain = max(1.0, vary.get("disturbance_gain", [1.0, 1.0])[1])
    # M^-1 of an arm whose masses are s times the base's is M_base^-1 / s,
    # and F, like the torques, scales with s.
    family = {
        "lambda_min_invM": sampled["lambda_min_invM"] / high,
        "lambda_max_invM": sampled["lambda_max_invM"] / low,
        "c3": sampled["c3"] * high, "c4": sampled["c4"] * high, "c5": sampled["c5"] * high,
        "alpha1_0": sampled["alpha1_0"] * gain, "alpha1_1": sampled["alpha1_1"] * gain,
    }
    if "disturbance_gain" in vary and "disturbance" not in base:
        raise SystemExit(f"{scenario_path}: vary.disturbance_gain scales the [disturbance] section, "
                         "which this scenario does not have")
    base.pop("bounds", None)
    base["controller"] = {**family, **base.get("controller", {})}
    return base


def joints_of(base):
    arm = base["arm"]
    kind = arm.get("kind")
    if kind == "urdf":
        return len(arm["joints"])
    if kind == "tapered":
        return arm["joints"]
    if kind == "planar":
        return len(arm["links"])
    return 2  # the built-in two-link arm


def draw(campaign, n, run):
    """Run `run`'s values, from its own seed."""
    seed = campaign["campaign"]["seed"] + run
    rng = random.Random(seed)
    vary = campaign["vary"]
    uniform = lambda key, default: rng.uniform(*vary.get(key, [default, default]))  # noqa: E731
    return {
        "run": run,
        "seed": seed,
        "mass_scales": [uniform("mass_scale", 1.0) for _ in range(n)],
        "disturbance_gain": uniform("disturbance_gain", 1.0),
        "payload": uniform("payload", 0.0),
        "initial_error": [uniform("initial_error", 0.0) for _ in range(n)],
    }


def run_scenario(base, spec):
    """The scenario of one run."""
    scenario = json.loads(json.dumps(base))
    scenario["name"] = f"run {spec['run']} (seed {spec['seed']})"
    scenario["arm"]["mass_scales"] = spec["mass_scales"]
    if spec["payload"] > 0.0:
        scenario["arm"]["payload"] = spec["payload"]
    if "disturbance" in scenario:
        d = scenario["disturbance"]
        d["amplitudes"] = [a * spec["disturbance_gain"] for a in d["amplitudes"]]
    scenario.setdefault("initial", {})["error"] = spec["initial_error"]
    return scenario


_CONTROLLERS = {}


def controller_path(fmu_bytes):
    """The campaign's controller FMU written once per worker process."""
    key = hash(fmu_bytes)
    if key not in _CONTROLLERS:
        path = os.path.join(tempfile.mkdtemp(prefix="campaign-"), "controller.fmu")
        with open(path, "wb") as f:
            f.write(fmu_bytes)
        _CONTROLLERS[key] = path
    return _CONTROLLERS[key]


def run_one(tool, fmu_bytes, scenario, spec, success, fmi):
    """One run through the tool, never raising: a failure is a row with its message."""
    row = dict(spec, status="ok", error="")
    start = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="campaign-run-") as folder:
            path = os.path.join(folder, "run.json")
            with open(path, "w") as f:
                json.dump(scenario, f)
            result = tool_json(tool, "simulate", "--scenario", path, "--json",
                               "--fmi", fmi, "--fmu", controller_path(fmu_bytes))
        if result["status"] != "ok":
            row["status"], row["error"] = "error", result["error"]
        else:
            summary = result["summary"]
            settle = dict((f"{t:g}", s) for t, s in summary["settling"])
            row.update(late_error=result["late_error"], final_error=summary["final_error"],
                       max_torque_step=summary["max_torque_step"],
                       total_variation=summary["total_variation"], **{"settle_1e-3": settle.get("0.001")})
            if not result["late_error"] <= success:
                row["status"] = "failed"
                row["error"] = f"max ||e|| over the second half {result['late_error']:.3e} above {success:g}"
    except Exception as error:  # recorded, never dropped
        row["status"], row["error"] = "error", f"{type(error).__name__}: {error}"
    row["seconds"] = time.perf_counter() - start
    return row


def done_runs(path):
    if not path.exists():
        return set()
    with open(path, newline="") as f:
        return {int(row["run"]) for row in csv.DictReader(f)}


def summarize(rows, wall_seconds, new_runs, workers):
    late = [(number(r["late_error"]), r) for r in rows if r["status"] != "error"]
    worst = max(late, key=lambda x: x[0], default=(None, None))
    return {
        "runs": len(rows),
        "ok": sum(r["status"] == "ok" for r in rows),
        "failed": sum(r["status"] == "failed" for r in rows),
        "errors": sum(r["status"] == "error" for r in rows),
        "workers": workers,
        "new_runs": new_runs,
        "wall_seconds": wall_seconds,
        "runs_per_second": new_runs / wall_seconds if wall_seconds > 0 and new_runs else None,
        "worst_late_error": worst[0],
        "worst_late_error_run": int(worst[1]["run"]) if worst[1] else None,
        "median_late_error": sorted(x for x, _ in late)[len(late) // 2] if late else None,
    }


def ranked(rows):
    """Errors first, then by max ||e|| over the second half, worst first."""
    return sorted(rows, key=lambda r: (r["status"] == "error", number(r["late_error"]) or 0.0), reverse=True)


def write_worst(rows, out, tool, fmi):
    lines = ["| run | seed | status | max ‖e‖ (second half) | disturbance gain | mass scales | payload | initial error | repeat with |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in ranked(rows)[:10]:
        scenario = out / "scenarios" / f"run_{int(r['run']):05}.json"
        lines.append(f"| {r['run']} | {r['seed']} | {r['status']}{': ' + r['error'] if r['error'] else ''} | "
                     f"{r['late_error']} | {r['disturbance_gain']} | {r['mass_scales']} | {r['payload']} | {r['initial_error']} | "
                     f"`{Path(tool).name} simulate --scenario {scenario} --fmi {fmi}` |")
    (out / "worst.md").write_text("\n".join(lines) + "\n")


def cross_check(rows, out, tool, count):
    """`count` ok runs repeated through fmpy from each run's SSP file; the
    largest relative difference of max ||e|| over the second half."""
    from fmpy_system import late_error

    ok = [r for r in rows if r["status"] != "error"]
    chosen = random.Random(0).sample(ok, min(count, len(ok)))
    worst = 0.0
    for r in chosen:
        scenario = out / "scenarios" / f"run_{int(r['run']):05}.json"
        ssp = out / "cross-check" / f"run_{int(r['run']):05}.ssp"
        ssp.parent.mkdir(exist_ok=True)
        subprocess.run([tool, "package", "--system", str(scenario), "--out", str(ssp)], check=True,
                       stdout=subprocess.DEVNULL)
        fmpy = late_error(str(ssp))
        rust = float(r["late_error"])
        difference = abs(fmpy - rust) / rust
        worst = max(worst, difference)
        print(f"  cross-check run {r['run']}: Rust master {rust:.6e}, fmpy {fmpy:.6e} (relative {difference:.1e})")
    return worst, len(chosen)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("campaign")
    parser.add_argument("--out", default="target/scenario-campaign")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (one thread each)")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler, instead of a LocalCluster")
    parser.add_argument("--tool", default="finite-time-controller")
    parser.add_argument("--scenario", help="the base scenario, instead of the campaign file's")
    parser.add_argument("--cross-check", type=int, default=0, metavar="K")
    parser.add_argument("--fmi", choices=["2", "3"], default="2",
                        help="the FMI version of the controller FMU every run goes through")
    parser.add_argument("--require-success", action="store_true", help="exit 1 unless every run succeeded")
    args = parser.parse_args()

    from dask.distributed import Client, LocalCluster, as_completed

    campaign_path = Path(args.campaign)
    with open(campaign_path, "rb") as f:
        campaign = tomllib.load(f)
    scenario_path = Path(args.scenario) if args.scenario else campaign_path.parent / campaign["campaign"]["scenario"]
    base = family_base(scenario_path.resolve(), campaign, args.tool)
    n = joints_of(base)
    out = Path(args.out)
    (out / "scenarios").mkdir(parents=True, exist_ok=True)
    # One controller FMU for every run: the nominal model is the campaign's.
    with open(out / "base.json", "w") as f:
        json.dump(base, f, indent=1)
    subprocess.run([args.tool, "package", "--controller-for", str(out / "base.json"), "--fmi", args.fmi,
                    "--out", str(out / "controller.fmu")], check=True, stdout=subprocess.DEVNULL)
    fmu_bytes = (out / "controller.fmu").read_bytes()
    results = out / "results.csv"
    done = done_runs(results)
    todo = [draw(campaign, n, run) for run in range(campaign["campaign"]["runs"]) if run not in done]
    for spec in todo:
        with open(out / "scenarios" / f"run_{spec['run']:05}.json", "w") as f:
            json.dump(run_scenario(base, spec), f, indent=1)
    print(f"{len(done)} runs already done, {len(todo)} to run")

    cluster = None if args.scheduler else LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                                       processes=True, dashboard_address=None)
    client = Client(args.scheduler or cluster)
    workers = len(client.scheduler_info()["workers"])
    success = campaign["campaign"]["success"]
    start = time.perf_counter()
    try:
        shared_fmu = client.scatter(fmu_bytes, broadcast=True)
        futures = [client.submit(run_one, args.tool, shared_fmu, run_scenario(base, spec), spec, success,
                                 args.fmi, pure=False) for spec in todo]
        new_file = not results.exists()
        with open(results, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
            if new_file:
                writer.writeheader()
            for k, future in enumerate(as_completed(futures), 1):
                writer.writerow(future.result())
                f.flush()
                if k % max(1, len(todo) // 20) == 0 or k == len(todo):
                    elapsed = time.perf_counter() - start
                    print(f"  {k}/{len(todo)} runs ({100 * k // len(todo)} %), {k / elapsed:.1f} runs/s", flush=True)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - start

    with open(results, newline="") as f:
        rows = list(csv.DictReader(f))
    summary = summarize(rows, wall, len(todo), workers)
    if args.cross_check:
        difference, count = cross_check(rows, out, args.tool, args.cross_check)
        summary["cross_check"] = {"runs": count, "largest_relative_difference": difference}
    print(write_report(out, rows, summary, "late_error", "max ||e|| over the second half", ".1f"))
    write_worst(rows, out, args.tool, args.fmi)
    if summary["worst_late_error"] is not None:
        print(f"worst max ||e|| over the second half: {summary['worst_late_error']:.3e} "
              f"(run {summary['worst_late_error_run']}); the 10 worst in {out / 'worst.md'}")
    if args.cross_check:
        print(f"fmpy cross-check of {count} runs: largest relative difference {difference:.1e}")
        if not difference <= CROSS_CHECK_TOLERANCE:
            print(f"the fmpy cross-check differs by more than {CROSS_CHECK_TOLERANCE:.0e} relative", file=sys.stderr)
            sys.exit(1)
    if args.require_success and summary["ok"] != summary["runs"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
