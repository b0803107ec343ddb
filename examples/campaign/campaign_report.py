"""What both campaign runners share: reading numbers back from results.csv,
and the report a campaign ends with: summary.json, the two histograms (an
error per run, log scale, and the time after which ||e|| stays at or below
1e-3) in distributions.png, and the line of counts."""
import json
import math
import os


def number(text):
    return float(text) if text not in ("", "None") else None


def plot(rows, error_key, error_label, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finished = [r for r in rows if r["status"] != "error"]
    errors = [float(r[error_key]) for r in finished]
    settles = [number(r["settle_1e-3"]) for r in finished if number(r["settle_1e-3"]) is not None]
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    left.hist([math.log10(max(x, 1e-12)) for x in errors], bins=30)
    left.set_xlabel(f"log10 {error_label} [rad]")
    left.set_ylabel("runs")
    right.hist(settles, bins=30)
    right.set_xlabel("time after which ||e|| <= 1e-3 [s]")
    figure.suptitle(f"{len(rows)} runs")
    figure.tight_layout()
    figure.savefig(path, dpi=110)


def write_report(out, rows, summary, error_key, error_label, rate_format):
    """Writes summary.json and distributions.png into `out`; returns the line of counts."""
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    plot(rows, error_key, error_label, os.path.join(out, "distributions.png"))
    rate = f"{summary['runs_per_second']:{rate_format}} runs/s" if summary["runs_per_second"] else "no new runs"
    return (f"{summary['runs']} runs on {summary['workers']} workers: {summary['ok']} ok, "
            f"{summary['failed']} failed, {summary['errors']} errors; {rate}")
