#!/bin/sh
# The tool as a user without Rust gets it: the manylinux2014 wheel `pip wheel .`
# builds (the tool linked by zig for glibc 2.17, which maturin checks, with
# every platform's FMU binaries in it),
# installed into a fresh virtual environment, then used from an empty folder
# with no cargo on the PATH: package (alone and with a URDF arm's nominal
# model), simulate, and the FMU it wrote driven by fmpy.
set -eu
cd "$(dirname "$0")/.."
root="$PWD"
rm -rf target/wheels target/wheel-venv
FTC_FMU_TARGETS=all MATURIN_PEP517_ARGS="--zig --compatibility manylinux2014" \
    python3 -m pip wheel . --no-deps --quiet --disable-pip-version-check -w target/wheels
wheel=$(ls target/wheels/finite_time_controller-*-manylinux2014_x86_64*.whl)
python3 -m venv target/wheel-venv
target/wheel-venv/bin/pip install --quiet --disable-pip-version-check "$wheel" fmpy==0.3.32
urdf=$(cd examples/urdf && python3 -c 'from arms import urdf_path; print(urdf_path("panda_description/urdf/panda.urdf"))')
work=$(mktemp -d)
mkdir "$work/fmpy" "$work/campaign"
cp examples/scenarios/three_link.toml "$work"
cp examples/fmpy/cosimulate.py "$work/fmpy"
cp examples/campaign/arm.py "$work/campaign"
cd "$work"
export PATH="$root/target/wheel-venv/bin:/usr/bin:/bin"
if command -v cargo; then echo "cargo is on the PATH; the wheel must work without it" >&2; exit 1; fi
finite-time-controller package --out FiniteTimeController.fmu | grep "binaries for linux64, aarch64-linux, win64, darwin64"
finite-time-controller package --urdf "$urdf" \
    --joints panda_joint1,panda_joint2,panda_joint3,panda_joint4,panda_joint5,panda_joint6,panda_joint7 \
    --lock panda_finger_joint1=0.02 --lock panda_finger_joint2=0.02 --out Panda.fmu
finite-time-controller simulate --scenario three_link.toml --out out
test -s out/three_link/trace.csv
python fmpy/cosimulate.py FiniteTimeController.fmu --expect-final 1e-6
echo "the wheel $(basename "$wheel") ($(wc -c < "$root/$wheel") bytes) works without Rust"
