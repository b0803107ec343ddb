"""The controller FMU under third-party masters, open loop: every master sets
the inputs of tests/data/open_loop_2dof.csv at each communication point, steps
the FMU and reads the torques; each run is compared with fmpy's.

    python3 tests/python/conformance.py FMU [--csv CSV] [--torques OUT]

Prints one table row per master with the largest torque difference to fmpy;
exits non-zero when a master differs by more than 1e-10 N m or fails.
`--torques` writes fmpy's torques (t, v[1], v[2]) for the Rust master's check.
"""
import argparse
import csv
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

LIBCOSIM_TOLERANCE = 1e-13
ROOT = Path(__file__).resolve().parents[2]


def read_signal(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return header, data


def by_fmpy(fmu, header, data, port=lambda name: name):
    """The reference run; `port` maps the controller's variable names to the
    FMU's (a container exposes them under names of its own)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    inputs = [vr[port(name)] for name in header[1:]]
    torques = [vr[port("v[1]")], vr[port("v[2]")]]
    h = data[1, 0] - data[0, 0]
    out = []
    for row in data[:-1]:
        slave.setReal(inputs, list(row[1:]))
        slave.doStep(currentCommunicationPoint=row[0], communicationStepSize=h)
        out.append(slave.getReal(torques))
    slave.terminate()
    slave.freeInstance()
    return np.array(out)


def by_libcosim(fmu, header, data):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    h = data[1, 0] - data[0, 0]
    execution = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))
    slave = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="ctrl"))
    vr = {v.name.decode(): v.reference for v in execution.slave_variables(slave)}
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    execution.add_manipulator(manipulator=manipulator)
    execution.add_observer(observer=observer)
    inputs = [vr[name] for name in header[1:]]
    torques = [vr["v[1]"], vr["v[2]"]]
    out = []
    for row in data[:-1]:
        manipulator.slave_real_values(slave, inputs, list(row[1:]))
        if not execution.step():
            raise RuntimeError(f"libcosim: the step from t = {row[0]} failed")
        out.append(observer.last_real_values(slave, torques))
    return np.array(out)


def container_port(name):
    """`q[1]` as the container exposes it here: `q_1`. Under the structured
    naming convention the container's automatic exposure takes `v[1]`, `v[2]`
    as elements of an array aggregate `v`, which an FMI 2.0 container cannot
    expose, and leaves the torques out; explicit rules expose each element."""
    return name.replace("[", "_").replace("]", "")


def by_container(fmu, header, data):
    from fmu_manipulation_toolbox.container import FMUContainer

    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        (folder / "controller.fmu").write_bytes(Path(fmu).read_bytes())
        h = data[1, 0] - data[0, 0]
        container = FMUContainer("ControllerContainer", folder, fmi_version=2)
        container.get_fmu("controller.fmu")
        for name in header[1:]:
            container.add_input(container_port(name), "controller.fmu", name)
        for name in ("v[1]", "v[2]"):
            container.add_output("controller.fmu", name, container_port(name))
        container.make_fmu("container.fmu", step_size=h)
        return by_fmpy(folder / "container.fmu", header, data, port=container_port)


def fmutool_check(fmu, version="2.0"):
    # The checker's own entry point, run by this interpreter: no dependence on
    # where pip put the `fmutool` script.
    checker = "import sys; from fmu_manipulation_toolbox.cli.fmutool import fmutool; sys.exit(fmutool())"
    result = subprocess.run([sys.executable, "-c", checker, "-input", str(fmu), "-check"],
                            capture_output=True, text=True)
    text = result.stdout + result.stderr
    ok = f"compliant with FMI-{version}" in text and "No semantic error" in text
    return ok, text


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("fmu", type=Path)
    parser.add_argument("--csv", type=Path, default=ROOT / "tests" / "data" / "open_loop_2dof.csv")
    parser.add_argument("--torques", type=Path)
    args = parser.parse_args()
    header, data = read_signal(args.csv)
    reference = by_fmpy(args.fmu, header, data)
    if args.torques:
        with open(args.torques, "w") as f:
            f.write("t,v[1],v[2]\n")
            for t, v in zip(data[1:, 0], reference):
                f.write(f"{float(t)!r},{float(v[0])!r},{float(v[1])!r}\n")
    failed = False
    print(f"| master | steps | largest |v - v_fmpy| (N m) |")
    print(f"|---|---|---|")
    # libcosim's time grid is whole nanoseconds, so its torques differ in the
    # last bits; the container runs the same calls as fmpy, bit for bit.
    masters = [
        ("libcosim (libcosimpy), inputs overridden", by_libcosim, LIBCOSIM_TOLERANCE),
        ("FMU container (fmu-manipulation-toolbox) under fmpy", by_container, 0.0),
    ]
    for name, run, tolerance in masters:
        try:
            torques = run(args.fmu, header, data)
            difference = float(np.max(np.abs(torques - reference)))
            print(f"| {name} | {len(torques)} | {difference:.1e} |")
            failed |= not difference <= tolerance
        except Exception as error:  # a master that fails is a row of the table too
            print(f"| {name} | failed | {error} |")
            failed = True
    compliant, text = fmutool_check(args.fmu)
    print(f"| fmutool -check (fmu-manipulation-toolbox) | | {'compliant' if compliant else 'NOT compliant'} |")
    if not compliant:
        print(text, file=sys.stderr)
        failed = True
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
