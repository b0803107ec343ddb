"""Prints the scenario file of a real arm for `finite-time-controller
simulate`: the URDF where example-robot-data installed it, the nominal model
10 % (Panda, xArm 7) or 15 % (UR5) off, packaged in the controller FMU; the
controller's rules are the ones it infers.

    python3 examples/urdf/scenario.py panda > panda.toml
    finite-time-controller simulate --scenario panda.toml
"""
import sys

from arms import ARMS, sines, urdf_path


def scenario(name):
    arm = ARMS[name]
    offsets, amplitudes, frequencies = sines(arm)
    locked = ", ".join(f"{joint} = {value}" for joint, value in arm["locked"].items())
    return f"""name = "{name}"
duration = 6.0
hold = "zero-order"

[arm]
kind = "urdf"
file = "{urdf_path(arm['urdf'])}"
joints = {arm['joints']!r}
locked = {{ {locked} }}

[disturbance]
amplitudes = {arm['disturbance']}
growth_rate = 1.0

[trajectory]
kind = "sines"
offsets = {offsets}
amplitudes = {amplitudes}
frequencies = {frequencies}

[initial]
q = {[round(x + 0.05, 6) for x in arm['posture']]}
v = "gravity"

[bounds]
samples = 300

[model]
mass_scale = {arm['mass_scale']}

[controller]
inertia_estimate = "packaged"
rho_model = 0.2
""".replace("'", '"')


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in ARMS:
        raise SystemExit(f"usage: scenario.py {{{'|'.join(ARMS)}}}")
    print(scenario(sys.argv[1]), end="")
