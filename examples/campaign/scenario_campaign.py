"""A robustness campaign over a scenario file's arm, on a Dask cluster: every
run is the scenario with the true arm's masses, the disturbance and the
initial error drawn from the run's seed, the nominal model and the declared
bounds fixed for the campaign. Each run is the pair of FMUs under the Rust
master: each Dask worker keeps one `worker` process of the tool, which loads
the FMUs once and answers a scenario with the JSON object `simulate --json`
prints for it; runs go to the workers in batches.

    python3 examples/campaign/scenario_campaign.py examples/campaign/two_link.toml \\
        --out target/scenario-campaign [--workers 2 | --scheduler tcp://host:8786] [--dashboard [ADDRESS]] \\
        [--tool finite-time-controller] [--scenario BASE] [--batch 20] [--per-run-process] \\
        [--verify K] [--cross-check K] [--require-success] [--fmi 3]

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
    [base]                # set on the base scenario for every run (its tables merged key by key)
    substeps = 1                   # the true arm's RK4 steps per control step

`--base KEY=VALUE` (TOML values, repeatable) sets one more, over the file's.
The bounds the controller is given hold for the whole family: those the tool
samples for the base arm (`bounds --scenario`, without the payload and with
the largest), the eigenvalue bounds widened by the mass range, `c3, c4, c5`
and the disturbance terms scaled by its largest factors. Each run's scenario is kept (OUT/scenarios/) so that any run
can be repeated with `simulate --scenario`. Results go to OUT/results.csv as
they arrive; a failed run is recorded with the FMU's message; a restart skips
the runs in the file; a run's warnings column holds what the FMUs warned
of (a coupling that changed, an error that grew, a torque that chatters). At
the end OUT holds summary.json (with where the
workers' time went: the runs' loops, the runs outside them, between runs),
distributions.png and worst.md (the 10 worst runs, with the command that
repeats each). With --verify K, K runs are repeated through `simulate --json`,
a process each, and their figures must be the same to the bit; with
--per-run-process every run is such a process. With --cross-check K, K of
the runs are repeated through fmpy (the SSP file of the run, its three FMUs
coupled by fmpy in Jacobi order) and must agree. With --fmi 3 every run goes
through the FMI 3.0 controller FMU (its n set to the arm's joints); the
cross-check's SSP file keeps the FMI 2.0 one, whose torques are the same.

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

import campaign_worker
from campaign_report import number, write_report
from campaign_worker import figures_of, run_batch, tool_json

PARAMETERS = ["disturbance_gain", "mass_scales", "payload", "initial_error"]
FIGURES = ["late_error", "final_error", "settle_1e-3", "max_torque_step", "total_variation"]
METRICS = FIGURES + ["loop_seconds", "seconds"]
COLUMNS = ["run", "seed", "status", "error", "warnings"] + PARAMETERS + METRICS
# The Rust master and fmpy couple the same FMUs; their figures part only by
# the last bits of fmpy's reference, computed in Python.
CROSS_CHECK_TOLERANCE = 1e-10


def load_scenario(path):
    with open(path, "rb") as f:
        return tomllib.load(f) if path.suffix == ".toml" else json.load(f)


def merged(scenario, settings):
    """`scenario` with `settings` set on it, tables merged key by key."""
    for key, value in settings.items():
        if isinstance(value, dict) and isinstance(scenario.get(key), dict):
            merged(scenario[key], value)
        else:
            scenario[key] = value
    return scenario


def base_setting(text):
    """`KEY=VALUE` of --base as {KEY: VALUE}, VALUE in TOML syntax."""
    key, separator, value = text.partition("=")
    if not separator or not key.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected KEY=VALUE, such as substeps=4")
    try:
        return {key.strip(): tomllib.loads(f"value = {value}")["value"]}
    except tomllib.TOMLDecodeError as e:
        raise argparse.ArgumentTypeError(f"{text!r}: the value is not TOML ({e})") from None


def sampled_bounds(tool, scenario):
    """The bounds `bounds --scenario` samples for the scenario dictionary."""
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "scenario.json")
        with open(path, "w") as f:
            json.dump(scenario, f)
        return tool_json(tool, "bounds", "--scenario", path, "--json")


def family_base(scenario_path, campaign, tool, settings=()):
    """The base scenario with its file paths made absolute, the campaign's
    [base] and `settings` set on it, and the family's bounds in [controller]."""
    base = load_scenario(scenario_path)
    arm = base.setdefault("arm", {})
    if "file" in arm:
        arm["file"] = str((scenario_path.parent / arm["file"]).resolve())
    trajectory = base.get("trajectory", {})
    if "file" in trajectory:
        trajectory["file"] = str((scenario_path.parent / trajectory["file"]).resolve())
    for setting in [campaign.get("base", {}), *settings]:
        merged(base, setting)
    arm = base["arm"]
    vary = campaign["vary"]
    sampled = sampled_bounds(tool, base)
    heaviest = vary.get("payload", [0.0, 0.0])[1]
    if heaviest > 0.0:
        # The payload lowers the eigenvalues of M^-1: the bounds hold over both ends.
        carrying = sampled_bounds(tool, dict(base, arm=dict(arm, payload=heaviest)))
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


def done_runs(path):
    if not path.exists():
        return set()
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames != COLUMNS:
            raise SystemExit(f"{path}: its columns are not this campaign's ({', '.join(COLUMNS)}); "
                             "move it away to run the campaign again")
        return {int(row["run"]) for row in reader}


def summarize(rows, wall_seconds, new_rows, workers):
    late = [(number(r["late_error"]), r) for r in rows if r["status"] != "error"]
    worst = max(late, key=lambda x: x[0], default=(None, None))
    # Where this call's worker time went: the runs' loops (the FMUs stepped),
    # the rest of each run (its scenario read, its FMUs set up, its figures
    # sent back), and the rest (scheduling, starting the workers, idle).
    capacity = wall_seconds * workers
    loops = sum(r["loop_seconds"] for r in new_rows)
    runs = sum(r["seconds"] for r in new_rows)
    return {
        "runs": len(rows),
        "ok": sum(r["status"] == "ok" for r in rows),
        "failed": sum(r["status"] == "failed" for r in rows),
        "errors": sum(r["status"] == "error" for r in rows),
        "warned": sum(bool(r.get("warnings")) for r in rows),
        "workers": workers,
        "new_runs": len(new_rows),
        "wall_seconds": wall_seconds,
        "runs_per_second": len(new_rows) / wall_seconds if wall_seconds > 0 and new_rows else None,
        "worker_seconds": {"loops": loops, "runs_outside_loops": runs - loops, "between_runs": capacity - runs},
        "overhead_fraction": (capacity - loops) / capacity if capacity > 0 and new_rows else None,
        "worst_late_error": worst[0],
        "worst_late_error_run": int(worst[1]["run"]) if worst[1] else None,
        "median_late_error": sorted(x for x, _ in late)[len(late) // 2] if late else None,
    }


def split_line(summary):
    spent = summary["worker_seconds"]
    total = sum(spent.values())
    part = lambda key: f"{spent[key]:.1f} s ({100 * spent[key] / total:.0f} %)"  # noqa: E731
    return (f"worker time {total:.1f} s: loops {part('loops')}, runs outside their loops "
            f"{part('runs_outside_loops')}, between runs {part('between_runs')}; "
            f"overhead {100 * summary['overhead_fraction']:.0f} %")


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


def verify(rows, out, tool, fmi, fmu, count):
    """`count` finished runs repeated through `simulate --json`, a process
    each, on the scenario file kept for the run; the number of runs whose
    figures differ in any bit."""
    finished = [r for r in rows if r["status"] != "error"]
    chosen = random.Random(1).sample(finished, min(count, len(finished)))
    differing = 0
    for r in chosen:
        scenario = out / "scenarios" / f"run_{int(r['run']):05}.json"
        alone = figures_of(tool_json(tool, "simulate", "--scenario", str(scenario), "--json", "--fmi", fmi,
                                     "--fmu", str(fmu)), 0.0)
        if any(number(r[key]) != alone[key] for key in FIGURES):
            differing += 1
            print(f"  run {r['run']}: the campaign's figures differ from simulate --json's "
                  f"({ {key: (r[key], alone[key]) for key in FIGURES} })")
    return differing, len(chosen)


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


def batches(items, size):
    return [items[k:k + size] for k in range(0, len(items), size)]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("campaign")
    parser.add_argument("--out", default="target/scenario-campaign")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (one thread each)")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler, instead of a LocalCluster")
    parser.add_argument("--dashboard", nargs="?", const=":8787", metavar="ADDRESS",
                        help="serve the LocalCluster's Dask dashboard (at :8787 unless given), or with --scheduler "
                             "the scheduler's, and print its address")
    parser.add_argument("--tool", default="finite-time-controller")
    parser.add_argument("--scenario", help="the base scenario, instead of the campaign file's")
    parser.add_argument("--base", type=base_setting, action="append", default=[], metavar="KEY=VALUE",
                        help="set on the base scenario for every run, over the campaign file's [base]")
    parser.add_argument("--batch", type=int, default=20, metavar="RUNS", help="runs per Dask task")
    parser.add_argument("--per-run-process", action="store_true",
                        help="one `simulate --json` process per run instead of a worker process per Dask worker")
    parser.add_argument("--verify", type=int, default=0, metavar="K",
                        help="repeat K runs through `simulate --json`; their figures must be the same to the bit")
    parser.add_argument("--cross-check", type=int, default=0, metavar="K")
    parser.add_argument("--fmi", choices=["2", "3"], default="2",
                        help="the FMI version of the controller FMU every run goes through")
    parser.add_argument("--require-success", action="store_true", help="exit 1 unless every run succeeded")
    args = parser.parse_args()

    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    campaign_path = Path(args.campaign)
    with open(campaign_path, "rb") as f:
        campaign = tomllib.load(f)
    scenario_path = Path(args.scenario) if args.scenario else campaign_path.parent / campaign["campaign"]["scenario"]
    base = family_base(scenario_path.resolve(), campaign, args.tool, args.base)
    n = joints_of(base)
    out = Path(args.out)
    (out / "scenarios").mkdir(parents=True, exist_ok=True)
    # One controller FMU for every run: the nominal model is the campaign's.
    with open(out / "base.json", "w") as f:
        json.dump(base, f, indent=1)
    controller = out / "controller.fmu"
    subprocess.run([args.tool, "package", "--controller-for", str(out / "base.json"), "--fmi", args.fmi,
                    "--out", str(controller)], check=True, stdout=subprocess.DEVNULL)
    fmu_bytes = controller.read_bytes()
    results = out / "results.csv"
    done = done_runs(results)
    todo = [draw(campaign, n, run) for run in range(campaign["campaign"]["runs"]) if run not in done]
    runs = [(run_scenario(base, spec), spec) for spec in todo]
    for scenario, spec in runs:
        with open(out / "scenarios" / f"run_{spec['run']:05}.json", "w") as f:
            json.dump(scenario, f, indent=1)
    print(f"{len(done)} runs already done, {len(todo)} to run")

    cluster = None if args.scheduler else LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                                       dashboard_address=args.dashboard)
    client = Client(args.scheduler or cluster)
    if args.dashboard:
        print(f"Dask dashboard: {client.dashboard_link}")
    # Workers import the runs' code by name, also those started on their own
    # (`dask worker`), which do not share this script's folder.
    client.upload_file(campaign_worker.__file__)
    if args.scheduler:
        client.wait_for_workers(1, timeout=120)
    workers = len(client.scheduler_info()["workers"])
    success = campaign["campaign"]["success"]
    new_rows = []
    start = time.perf_counter()
    try:
        shared_fmu = client.scatter(fmu_bytes, broadcast=True)
        futures = [client.submit(run_batch, args.tool, shared_fmu, batch, success, args.fmi, args.per_run_process,
                                 pure=False) for batch in batches(runs, max(1, args.batch))]
        new_file = not results.exists()
        with open(results, "a", newline="") as f, tqdm(total=len(todo), unit="run", mininterval=1.0,
                                                         disable=not todo) as bar:
            writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
            if new_file:
                writer.writeheader()
            for future in as_completed(futures):
                batch = future.result()
                writer.writerows(batch)
                f.flush()
                new_rows.extend(batch)
                bar.update(len(batch))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - start

    with open(results, newline="") as f:
        rows = list(csv.DictReader(f))
    summary = summarize(rows, wall, new_rows, workers)
    if args.verify:
        differing, verified = verify(rows, out, args.tool, args.fmi, controller, args.verify)
        summary["verify"] = {"runs": verified, "differing": differing}
    if args.cross_check:
        difference, count = cross_check(rows, out, args.tool, args.cross_check)
        summary["cross_check"] = {"runs": count, "largest_relative_difference": difference}
    print(write_report(out, rows, summary, "late_error", "max ||e|| over the second half", ".1f"))
    if new_rows:
        print(split_line(summary))
    write_worst(rows, out, args.tool, args.fmi)
    if summary["worst_late_error"] is not None:
        print(f"worst max ||e|| over the second half: {summary['worst_late_error']:.3e} "
              f"(run {summary['worst_late_error_run']}); the 10 worst in {out / 'worst.md'}")
    if summary["warned"]:
        print(f"{summary['warned']} runs logged a warning: the warnings column of {results}")
    failed = False
    if args.verify:
        print(f"{verified} runs repeated through simulate --json: {verified - differing} with the same figures to the bit")
        failed |= differing > 0
    if args.cross_check:
        print(f"fmpy cross-check of {count} runs: largest relative difference {difference:.1e}")
        if not difference <= CROSS_CHECK_TOLERANCE:
            print(f"the fmpy cross-check differs by more than {CROSS_CHECK_TOLERANCE:.0e} relative", file=sys.stderr)
            failed = True
    if failed or (args.require_success and summary["ok"] != summary["runs"]):
        sys.exit(1)


if __name__ == "__main__":
    main()
