#!/usr/bin/env bash
# Sets up (Debian packages), builds the release preset and runs rowpilot on the
# bundled example: the electronic-differential table of the paper's prototype,
# exact kinematics beside the paper's eq. (1)-(4), for a 2.778 m/s counter-phase
# turn swept from 0 to 30 degrees.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"

vehicle=examples/vehicles/paper_prototype.yaml
set -x
build/release/bin/rowpilot vehicle check --vehicle "$vehicle"
build/release/bin/rowpilot eds --vehicle "$vehicle" --mode counter-phase --speed 2.778 --steer 15 --model both
build/release/bin/rowpilot eds --vehicle "$vehicle" --mode counter-phase --speed 2.778 --sweep 0:30:5 --model both
