#!/usr/bin/env bash
# Sets up (Debian packages), builds the release preset and runs rowpilot on the
# bundled examples: the electronic-differential table of the paper's prototype
# (exact kinematics beside the paper's eq. (1)-(4), a 2.778 m/s counter-phase
# turn swept from 0 to 30 degrees), then the real 92-row vineyard: its lanes
# and headland for that robot, drawn to build/demo/vineyard.svg and .png.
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
mkdir -p build/demo
build/release/bin/rowpilot map info examples/fields/jojos_vineyard.geojson --vehicle "$vehicle" | head -n 16
build/release/bin/rowpilot map render examples/fields/jojos_vineyard.geojson --vehicle "$vehicle" --out build/demo/vineyard.svg
build/release/bin/rowpilot map render examples/fields/jojos_vineyard.geojson --vehicle "$vehicle" --out build/demo/vineyard.png
