"""An SSP file written by `finite-time-controller package --system`, its
FMUs coupled by fmpy in Jacobi order the way the tool's Rust master couples
them: parameters set in initialization mode, every connection brought up to
date once at the start time, then at every step every output read, every
input set, every FMU stepped. The campaign's cross-check.

    python3 examples/campaign/fmpy_system.py run.ssp [--step 0.001]

Prints max ||arm.q - trajectory.q_d|| over the second half of the run.
"""
import argparse
import shutil
import tempfile
import zipfile
from xml.etree import ElementTree

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.ssp.ssd import read_ssd


class Component:
    def __init__(self, folder, element):
        path = f"{folder}/{element.source}"
        description = read_model_description(path)
        self.variables = {v.name: v for v in description.modelVariables}
        self.unzipped = extract(path)
        self.fmu = FMU2Slave(guid=description.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=description.coSimulation.modelIdentifier,
                             instanceName=element.name)
        self.parameters = [p for binding in element.parameterBindings
                           for values in binding.parameterValues for p in values.parameters]

    def reference(self, name):
        return self.variables[name].valueReference

    def start(self, start_time):
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        for p in self.parameters:
            if p.type == "Integer":
                self.fmu.setInteger([self.reference(p.name)], [int(p.value)])
            else:
                self.fmu.setReal([self.reference(p.name)], [float(p.value)])
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)


def default_experiment(ssd_path):
    """Start and stop time of the file's DefaultExperiment (fmpy's reader
    leaves it out)."""
    for element in ElementTree.parse(ssd_path).iter():
        if element.tag.endswith("}DefaultExperiment"):
            return float(element.get("startTime", 0.0)), float(element.get("stopTime"))
    raise SystemExit(f"{ssd_path}: no DefaultExperiment, so no stop time")


def late_error(path, step=1e-3):
    ssd = read_ssd(path)
    system = ssd.system
    folder = tempfile.mkdtemp()
    try:
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder)
        components = {e.name: Component(folder, e) for e in system.elements}
        start, stop = default_experiment(f"{folder}/SystemStructure.ssd")
        links = [(components[c.startElement], components[c.startElement].reference(c.startConnector),
                  components[c.endElement], components[c.endElement].reference(c.endConnector))
                 for c in system.connections]
        try:
            for component in components.values():
                component.start(start)

            def exchange():
                values = [source.fmu.getReal([out])[0] for source, out, _, _ in links]
                for (_, _, target, into), value in zip(links, values):
                    target.fmu.setReal([into], [value])

            arm, trajectory = components["arm"], components["trajectory"]
            n = sum(1 for name in arm.variables if name.startswith("q["))
            q = [arm.reference(f"q[{i}]") for i in range(1, n + 1)]
            q_d = [trajectory.reference(f"q_d[{i}]") for i in range(1, n + 1)]
            exchange()
            steps = round((stop - start) / step)
            late = 0.0
            for k in range(steps + 1):
                t = start + k * step
                error = float(np.linalg.norm(np.array(arm.fmu.getReal(q)) - np.array(trajectory.fmu.getReal(q_d))))
                if t >= start + (stop - start) / 2 - 1e-12:
                    late = max(late, error)
                if k == steps:
                    break
                exchange()
                for component in components.values():
                    component.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        finally:
            for component in components.values():
                component.close()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return late


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("ssp")
    parser.add_argument("--step", type=float, default=1e-3)
    args = parser.parse_args()
    print(f"max ||e|| over the second half: {late_error(args.ssp, args.step):.6e}")


if __name__ == "__main__":
    main()
