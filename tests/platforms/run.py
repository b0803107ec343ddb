"""The FMUs' Windows and ARM Linux binaries run before they ship.

Writes the SSP file of a scenario with the tool, unpacks its three FMUs into a
folder whose name has a space and non-ASCII letters, and couples them with
tests/platforms/cosimulate.c built for each platform: natively for linux64,
with mingw-w64 for win64 (run under Wine, once for each form of resource URI a
Windows master hands), with zig for aarch64-linux (run under qemu-user). The ARM run's torques must
equal the native run's bit for bit, the Windows runs' to --tolerance (its C
runtime rounds some functions differently); prints the largest difference of
each. First fmpy validates the three FMUs and the FMI 3.0
controller FMU, every platform's binary in them, and fmu-manipulation-toolbox's
checker must find them compliant.

usage: run.py TOOL SCENARIO WORK [--steps N] [--tolerance T]
"""

import argparse
import csv
import os
import shutil
import subprocess
import sys
import urllib.parse
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
EXTENSIONS = {"linux64": "so", "aarch64-linux": "so", "win64": "dll"}


def run(command, **kwargs):
    result = subprocess.run(command, capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        sys.exit(f"{' '.join(map(str, command))} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}")
    return result.stdout


def check_fmus(fmus):
    """fmpy's validation and fmu-manipulation-toolbox's checker on each FMU."""
    from fmpy import read_model_description, supported_platforms
    from fmpy.validation import validate_fmu
    checker = "import sys; from fmu_manipulation_toolbox.cli.fmutool import fmutool; sys.exit(fmutool())"
    problems = []
    for fmu in fmus:
        version = read_model_description(fmu, validate=False).fmiVersion
        problems += [f"{fmu.name}: {p}" for p in validate_fmu(str(fmu))]
        result = subprocess.run([sys.executable, "-c", checker, "-input", str(fmu), "-check"],
                                capture_output=True, text=True)
        text = result.stdout + result.stderr
        if f"compliant with FMI-{version}" not in text or "No semantic error" not in text:
            problems.append(f"{fmu.name}: the checker says\n{text}")
        print(f"{fmu.name} (FMI {version}, {fmu.stat().st_size / 1e6:.2f} MB): fmpy finds "
              f"{', '.join(supported_platforms(str(fmu)))}, valid; the checker: compliant")
    if problems:
        sys.exit("\n".join(problems))


def build_drivers(work):
    """The driver for each platform, and the command prefix that runs it."""
    source = HERE / "cosimulate.c"
    native = work / "cosimulate"
    run(["gcc", "-O2", "-std=c99", "-o", native, source, "-ldl"])
    windows = work / "windows"
    windows.mkdir(exist_ok=True)
    run(["x86_64-w64-mingw32-gcc", "-O2", "-o", windows / "cosimulate.exe", source])
    run(["x86_64-w64-mingw32-gcc", "-O2", "-shared", "-o", windows / "bcryptprimitives.dll",
         HERE / "bcryptprimitives.c", "-ladvapi32"])
    arm = work / "cosimulate-aarch64"
    run([sys.executable, "-m", "ziglang", "cc", "-target", "aarch64-linux-gnu.2.17", "-O2",
         "-std=c99", "-o", arm, source, "-ldl"])
    wine_prefix = work / "wine"
    environment = dict(os.environ, WINEPREFIX=str(wine_prefix), WINEDEBUG="-all",
                       WINEDLLOVERRIDES="mscoree,mshtml=")
    return {
        "linux64": ([str(native)], None),
        "win64": (["wine", str(windows / "cosimulate.exe")], environment),
        "aarch64-linux": (["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu", str(arm)], None),
    }


def windows_path(path):
    """`path` as Wine's Z: drive names it."""
    return "Z:" + str(path).replace("/", "\\")


def resource_uris(folder, platform):
    """The resource URIs a master on `platform` hands, each form of them."""
    if platform != "win64":
        return {"file:///": "file://" + urllib.parse.quote(str(folder))}
    drive_path = "Z:" + urllib.parse.quote(str(folder))
    return {
        "file:///Z:/": "file:///" + drive_path,
        "file:/Z:/": "file:/" + drive_path,
        "file://localhost/Z:/": "file://localhost/" + drive_path,
    }


def read_system(ssp, work):
    """The components (name -> unpacked folder), connections and parameters of `ssp`."""
    folder = work / "unpacked système ü"
    shutil.rmtree(folder, ignore_errors=True)
    with zipfile.ZipFile(ssp) as archive:
        archive.extractall(folder)
    root = ElementTree.parse(folder / "SystemStructure.ssd").getroot()
    components, parameters = {}, []
    for component in root.iter(SSD + "Component"):
        name, source = component.get("name"), component.get("source")
        unpacked = folder / "fmus" / name
        with zipfile.ZipFile(folder / source) as archive:
            archive.extractall(unpacked)
        components[name] = unpacked
        for parameter in component.iter(SSV + "Parameter"):
            for kind in ("Real", "Integer"):
                value = parameter.find(SSV + kind)
                if value is not None:
                    parameters.append((name, parameter.get("name"), kind, value.get("value")))
    connections = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                   for c in root.iter(SSD + "Connection")]
    return components, connections, parameters


def description(folder):
    root = ElementTree.parse(folder / "modelDescription.xml").getroot()
    identifier = root.find("CoSimulation").get("modelIdentifier")
    references = {v.get("name"): v.get("valueReference") for v in root.iter("ScalarVariable")}
    return root.get("guid"), identifier, references


def write_plan(path, components, connections, parameters, platform, uri_form):
    lines, described = [], {}
    for name, folder in components.items():
        guid, identifier, references = described[name] = description(folder)
        library = folder / "binaries" / platform / f"{identifier}.{EXTENSIONS[platform]}"
        if not library.is_file():
            sys.exit(f"{name}: the FMU has no {platform} binary ({library})")
        shown = windows_path(library) if platform == "win64" else str(library)
        uri = resource_uris(folder / "resources", platform)[uri_form]
        lines.append(f"fmu {name}\t{shown}\t{guid}\t{uri}")
    for name, variable, kind, value in parameters:
        lines.append(f"{kind.lower()} {name} {described[name][2][variable]} {value}")
    for start, start_connector, end, end_connector in connections:
        lines.append(f"link {start} {described[start][2][start_connector]} {end} {described[end][2][end_connector]}")
    torques = sorted((n for n in described["controller"][2] if n.startswith("v[")), key=lambda n: int(n[2:-1]))
    for name in torques:
        lines.append(f"record controller {described['controller'][2][name]}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return torques


def load_csv(path):
    with open(path, newline="") as f:
        return [[float(x) for x in row] for row in csv.reader(f)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tool")
    parser.add_argument("scenario")
    parser.add_argument("work", type=Path)
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--step-size", type=float, default=1e-3)
    parser.add_argument("--tolerance", type=float, default=1e-12)
    args = parser.parse_args()
    work = args.work.resolve()
    work.mkdir(parents=True, exist_ok=True)
    ssp = work / "system.ssp"
    said = run([args.tool, "package", "--system", args.scenario, "--out", ssp])
    print(said.strip())
    components, connections, parameters = read_system(ssp, work)
    fmi3 = work / "FiniteTimeController3.fmu"
    run([args.tool, "package", "--fmi", "3", "--out", fmi3])
    check_fmus(sorted((work / "unpacked système ü" / "resources").glob("*.fmu")) + [fmi3])
    drivers = build_drivers(work)
    reference = None
    failures = []
    for platform, (command, environment) in drivers.items():
        for uri_form in resource_uris(work, platform):
            plan = work / f"plan-{platform}.txt"
            torques = write_plan(plan, components, connections, parameters, platform, uri_form)
            out = work / f"torques-{platform}.csv"
            shown_plan = windows_path(plan) if platform == "win64" else str(plan)
            shown_out = windows_path(out) if platform == "win64" else str(out)
            run(command + [shown_plan, str(args.steps), repr(args.step_size), shown_out], env=environment)
            rows = load_csv(out)
            if len(rows) != args.steps + 1:
                failures.append(f"{platform} ({uri_form}): {len(rows)} rows, expected {args.steps + 1}")
                continue
            if reference is None:
                reference = rows
                print(f"{platform}: {args.steps} steps, {len(torques)} torques, "
                      f"|v| at the end {max(abs(x) for x in rows[-1][1:]):.6g} N m")
                continue
            difference = max(abs(a - b) for r, s in zip(rows, reference) for a, b in zip(r[1:], s[1:]))
            same = sum(r[1:] == s[1:] for r, s in zip(rows, reference))
            print(f"{platform} (resource URI {uri_form}...): largest torque difference from linux64 "
                  f"{difference:.3g} N m, {same} of {len(rows)} points bit for bit")
            tolerance = args.tolerance if platform == "win64" else 0.0
            if not difference <= tolerance:
                failures.append(f"{platform} ({uri_form}): torques differ by {difference:.3g} N m")
    if failures:
        sys.exit("\n".join(failures))


if __name__ == "__main__":
    main()
