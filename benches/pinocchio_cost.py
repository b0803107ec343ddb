"""Pinocchio's cost per evaluation on a robot of example-robot-data, through
its Python binding, for benches/dynamics.rs to print beside this project's:

    python3 benches/pinocchio_cost.py ROBOT SAMPLES.json

SAMPLES.json holds the states to evaluate at ("q", "qdot", "qddot", "tau").
Prints one JSON object: nanoseconds per call of crba, rnea, aba and
computeRNEADerivatives (the part of F = dtau/dq q' + dtau/dv q'' that is
Pinocchio's C++; the two products are left out), and of a call that does
almost nothing (isNormalized on a model of revolute joints), the binding's
overhead.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "python"))
from pinocchio_reference import configuration, reduced_model  # noqa: E402


def per_call(function, states, rounds=5, repeat=2000):
    """The best of `rounds` runs of `repeat` passes over `states`, in ns per call."""
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter_ns()
        for _ in range(repeat):
            for state in states:
                function(*state)
        best = min(best, (time.perf_counter_ns() - start) / (repeat * len(states)))
    return best


def main():
    robot, samples = sys.argv[1], json.load(open(sys.argv[2]))
    model, _, _, _ = reduced_model(robot)
    data = model.createData()
    states = [
        (configuration(model, np.array(s["q"])), np.array(s["qdot"]),
         np.array(s["qddot"]), np.array(s["tau"]))
        for s in samples
    ]
    costs = {
        "crba": per_call(lambda q, v, a, t: pin.crba(model, data, q), states),
        "rnea": per_call(lambda q, v, a, t: pin.rnea(model, data, q, v, a), states),
        "aba": per_call(lambda q, v, a, t: pin.aba(model, data, q, v, t), states),
        "rnea_derivatives": per_call(
            lambda q, v, a, t: pin.computeRNEADerivatives(model, data, q, v, a), states),
        "overhead": per_call(lambda q, v, a, t: pin.isNormalized(model, q), states),
        "pinocchio": pin.__version__,
    }
    print(json.dumps(costs))


if __name__ == "__main__":
    main()
