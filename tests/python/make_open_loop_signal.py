"""Writes tests/data/open_loop_2dof.csv: the measured and desired motion of a
2-joint arm at every communication point (h = 1 ms, 1 s), the open-loop input
signal that every master drives the controller FMU with.

    python3 tests/python/make_open_loop_signal.py [OUT]

The desired motion is the reference scenario's (0.5 sin t, 0.4 sin 1.5t); the
measured one is off it by 0.1 cos(3t + i), with the matching derivatives.
"""
import math
import sys
from pathlib import Path

STEP = 1e-3
STEPS = 1000
COLUMNS = ["q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot"]


def desired(t, i):
    amplitude, frequency = [(0.5, 1.0), (0.4, 1.5)][i]
    w = frequency
    return [
        amplitude * math.sin(w * t),
        amplitude * w * math.cos(w * t),
        -amplitude * w * w * math.sin(w * t),
        -amplitude * w ** 3 * math.cos(w * t),
    ]


def offset(t, i):
    return [
        0.1 * math.cos(3 * t + i),
        -0.3 * math.sin(3 * t + i),
        -0.9 * math.cos(3 * t + i),
    ]


def row(t):
    values = {}
    for i in range(2):
        d = desired(t, i)
        o = offset(t, i)
        values.setdefault("q", []).append(d[0] + o[0])
        values.setdefault("qdot", []).append(d[1] + o[1])
        values.setdefault("qddot", []).append(d[2] + o[2])
        for name, x in zip(COLUMNS[3:], d):
            values.setdefault(name, []).append(x)
    return [t] + [x for name in COLUMNS for x in values[name]]


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "data" / "open_loop_2dof.csv"
    header = ["t"] + [f"{name}[{i}]" for name in COLUMNS for i in (1, 2)]
    lines = [",".join(header)]
    for k in range(STEPS + 1):
        lines.append(",".join(repr(x) for x in row(k * STEP)))
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}: {STEPS + 1} rows")


if __name__ == "__main__":
    main()
