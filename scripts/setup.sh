#!/usr/bin/env bash
# Installs every Debian 12 package rowpilot needs to build, test and benchmark.
# Run as root (as the README commands do). As another user it prints the exact
# apt-get line to run and exits 1.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # libraries found with find_package in CMakeLists.txt
  libeigen3-dev
  libompl-dev
  # OMPL's CMake config links these, and libompl-dev does not pull them in
  libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libode-dev
  libboost-dev
  libceres-dev
  liboctomap-dev
  libgeographiclib-dev
  libcli11-dev
  libyaml-cpp-dev
  nlohmann-json3-dev
  libtinyxml2-dev
  # Shapefile, KML/KMZ, GeoPackage and GML fields
  libgdal-dev
  # HMAC-SHA256 of authenticated pose datagrams (libcrypto)
  libssl-dev
  # drawing fields and runs (SVG and PNG) and the font for their labels
  libcairo2-dev fonts-dejavu-core
  # the Mega firmware (avr-gcc, avr-libc), its simulator (simavr) and avrdude to flash a board
  gcc-avr avr-libc binutils-avr simavr libsimavr-dev libelf-dev avrdude
  # the Python package (pybind11, numpy) and its tests and examples (PyYAML: the
  # protocol test that reads vehicle profiles from the documents alone)
  python3-dev pybind11-dev python3-numpy python3-pytest python3-pytest-xdist python3-matplotlib python3-yaml
  # tests and benchmarks; clang for the libFuzzer target; the formatter and
  # linter CI runs (scripts/lint.sh)
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  clang-14 libclang-rt-14-dev clang-format-14 clang-tidy-14
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#PACKAGES[@]} Debian packages are installed"
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "setup: missing Debian packages; as root, run:" >&2
  echo "  apt-get update && apt-get install -y --no-install-recommends ${missing[*]}" >&2
  exit 1
fi

echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
