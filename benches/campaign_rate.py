"""A campaign's rate through the tool's worker processes beside one
`simulate --json` process per run, in the same session, on the same runs:

    python3 benches/campaign_rate.py [--tool target/release/finite-time-controller] \\
        [--campaign examples/campaign/two_link.toml] [--scenario BASE] [--workers 2] \\
        [--against-base KEY=VALUE]

Prints the runs per second of each path, their ratio, where the workers' time
went, and whether every run's figures are the same in both (they must be, to
the bit). With --against-base the second path is the worker processes again,
with KEY=VALUE set on the base scenario (scenario_campaign.py --base), and the
largest relative change of each figure between the two is printed instead."""
import argparse
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

CAMPAIGN = Path(__file__).resolve().parent.parent / "examples" / "campaign" / "scenario_campaign.py"
sys.path.insert(0, str(CAMPAIGN.parent))
from scenario_campaign import FIGURES  # noqa: E402


def campaign(args, out, *extra):
    command = [sys.executable, str(CAMPAIGN), args.campaign, "--out", str(out), "--workers", str(args.workers),
               "--tool", args.tool, *extra]
    if args.scenario:
        command += ["--scenario", args.scenario]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(out / "summary.json") as f:
        summary = json.load(f)
    with open(out / "results.csv", newline="") as f:
        figures = {r["run"]: [r[key] for key in FIGURES] for r in csv.DictReader(f)}
    return summary, figures


def largest_relative_changes(figures, against):
    """For each figure, the largest |a - b| / |a| over the runs (0 where both are 0)."""
    changes = [0.0] * len(FIGURES)
    for run, values in figures.items():
        for k, (a, b) in enumerate(zip(values, against[run])):
            a, b = float(a), float(b)
            if a != b:
                changes[k] = max(changes[k], abs(a - b) / abs(a) if a else float("inf"))
    return dict(zip(FIGURES, changes))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tool", default="target/release/finite-time-controller")
    parser.add_argument("--campaign", default="examples/campaign/two_link.toml")
    parser.add_argument("--scenario")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--against-base", metavar="KEY=VALUE",
                        help="compare with the worker path under this base setting instead of a process per run")
    args = parser.parse_args()
    args.tool = str(Path(args.tool).resolve())
    first_name = "a worker process per Dask worker"
    if args.against_base:
        first_name += ", the campaign file's base"
        second_name, second_options = f"the same, `{args.against_base}` set", ["--base", args.against_base]
    else:
        second_name, second_options = "a `simulate --json` process per run", ["--per-run-process"]
    with tempfile.TemporaryDirectory() as folder:
        workers, worker_figures = campaign(args, Path(folder) / "workers")
        second, second_figures = campaign(args, Path(folder) / "second", *second_options)
    print(f"{args.campaign}, {workers['runs']} runs, {args.workers} workers")
    print("| path | wall | runs per second | overhead |")
    print("|---|---|---|---|")
    for name, summary in [(first_name, workers), (second_name, second)]:
        print(f"| {name} | {summary['wall_seconds']:.1f} s | {summary['runs_per_second']:.1f} | "
              f"{100 * summary['overhead_fraction']:.0f} % |")
    print(f"ratio {workers['runs_per_second'] / second['runs_per_second']:.2f}")
    print(f"worker seconds, worker path: {workers['worker_seconds']}")
    if args.against_base:
        changes = largest_relative_changes(worker_figures, second_figures)
        print("largest relative change of each figure: "
              + ", ".join(f"{key} {change:.1e}" for key, change in changes.items()))
        return
    same = worker_figures == second_figures
    print(f"every run's figures the same to the bit in both: {same}")
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
