"""Checks that two campaigns' results.csv files hold the same runs with the
same figures, character for character; exits 1 naming the first run and
column that differ."""

import argparse
import csv
import sys
from pathlib import Path


def load(folder, columns):
    path = Path(folder) / "results.csv"
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in ["run", *columns] if c not in (reader.fieldnames or [])]
        if missing:
            sys.exit(f"{path} has no column {', '.join(missing)}")
        return {row["run"]: {c: row[c] for c in columns} for row in reader}


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("first", help="a campaign's output folder")
    parser.add_argument("second", help="the other campaign's output folder")
    parser.add_argument("--columns", required=True, help="comma-separated columns to compare")
    parser.add_argument("--runs", type=int, required=True, help="how many runs each must hold")
    args = parser.parse_args()
    columns = args.columns.split(",")
    first, second = load(args.first, columns), load(args.second, columns)
    for folder, runs in ((args.first, first), (args.second, second)):
        if len(runs) != args.runs:
            sys.exit(f"{folder}/results.csv holds {len(runs)} runs, expected {args.runs}")
    if first.keys() != second.keys():
        sys.exit(f"the runs differ: {sorted(first.keys() ^ second.keys())[:5]} are in one file only")
    for run, figures in sorted(first.items()):
        for column in columns:
            if figures[column] != second[run][column]:
                sys.exit(
                    f"run {run}, {column}: {figures[column]} in {args.first}, "
                    f"{second[run][column]} in {args.second}"
                )
    print(f"{args.runs} runs, the same {', '.join(columns)} in {args.first} and {args.second}")


if __name__ == "__main__":
    main()
