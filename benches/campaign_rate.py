"""A campaign's rate through the tool's worker processes beside one
`simulate --json` process per run, in the same session, on the same runs:

    python3 benches/campaign_rate.py [--tool target/release/finite-time-controller] \\
        [--campaign examples/campaign/two_link.toml] [--scenario BASE] [--workers 2]

Prints the runs per second of each path, their ratio, where the workers' time
went, and whether every run's figures are the same in both (they must be, to
the bit)."""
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


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tool", default="target/release/finite-time-controller")
    parser.add_argument("--campaign", default="examples/campaign/two_link.toml")
    parser.add_argument("--scenario")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    args.tool = str(Path(args.tool).resolve())
    with tempfile.TemporaryDirectory() as folder:
        workers, worker_figures = campaign(args, Path(folder) / "workers")
        processes, process_figures = campaign(args, Path(folder) / "processes", "--per-run-process")
    print(f"{args.campaign}, {workers['runs']} runs, {args.workers} workers")
    print("| path | wall | runs per second | overhead |")
    print("|---|---|---|---|")
    for name, summary in [("a worker process per Dask worker", workers), ("a `simulate --json` process per run", processes)]:
        print(f"| {name} | {summary['wall_seconds']:.1f} s | {summary['runs_per_second']:.1f} | "
              f"{100 * summary['overhead_fraction']:.0f} % |")
    print(f"ratio {workers['runs_per_second'] / processes['runs_per_second']:.1f}")
    print(f"worker seconds, worker path: {workers['worker_seconds']}")
    same = worker_figures == process_figures
    print(f"every run's figures the same to the bit in both: {same}")
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
