#!/bin/sh
# What the test suite needs beyond the Rust toolchain: the Python side (pip),
# from Debian's packages the font the plots use, the libraries the prebuilt
# fmusim loads (OMSimulator's are on every Debian 12 machine), valgrind
# (the instruction counts of tests/loop_instructions.rs), mingw-w64, Wine,
# qemu-user and ARM's C library (the FMUs' Windows and ARM Linux binaries,
# built and run by tests/portability.rs), the Rust targets of every platform
# the FMUs carry a binary for, rust-fmi's fmi-sim, built once into
# target/fmi-sim (its bindings need libclang), and cofmpy in its own virtual
# environment, target/cofmpy.
set -eu
cd "$(dirname "$0")/.."
packages="fonts-dejavu-core libxml2 libminizip1 libsundials-cvode6 libclang-dev valgrind mingw-w64 wine64 qemu-user libc6-arm64-cross"
missing=""
for package in $packages; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing="$missing $package"
done
if [ -n "$missing" ]; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing
    else
        echo "the tests need the Debian packages:$missing (sudo apt-get install$missing)" >&2
        exit 1
    fi
fi
rustup target add x86_64-pc-windows-gnu aarch64-unknown-linux-gnu x86_64-apple-darwin aarch64-apple-darwin
python3 -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
[ -x target/cofmpy/bin/python ] || {
    python3 -m venv target/cofmpy &&
        target/cofmpy/bin/pip install --quiet --no-cache-dir --disable-pip-version-check -r tests/python/cofmpy-requirements.txt
}
[ -x target/fmi-sim/bin/fmi-sim ] ||
    cargo install fmi-sim --version 0.7.0 --locked --quiet --root target/fmi-sim --target-dir target/fmi-sim/build
rm -rf target/fmi-sim/build
