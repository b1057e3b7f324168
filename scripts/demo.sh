#!/usr/bin/env bash
# Sets up (Debian packages), builds the rowpilot executable (release preset,
# nothing else: no tests, benchmarks or Python module) and runs rowpilot's main
# job on the bundled examples: it plans the example field and the real 92-row
# vineyard for the paper's prototype (every lane, every headland transition
# with its steering mode, explained for the small field) and draws both to
# build/demo/*.svg and .png; before that, the electronic-differential table of
# the prototype (exact kinematics beside the paper's eq. (1)-(4)); after, the
# path-following scenario suite and the paper's bench experiment in simulation.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target rowpilot

vehicle=examples/vehicles/paper_prototype.yaml
set -x
build/release/bin/rowpilot vehicle check --vehicle "$vehicle"
build/release/bin/rowpilot eds --vehicle "$vehicle" --mode counter-phase --speed 2.778 --steer 15 --model both
build/release/bin/rowpilot eds --vehicle "$vehicle" --mode counter-phase --speed 2.778 --sweep 0:30:5 --model both
mkdir -p build/demo
build/release/bin/rowpilot map info examples/fields/jojos_vineyard.geojson --vehicle "$vehicle" | head -n 16
build/release/bin/rowpilot plan --field examples/fields/example_local.geojson --vehicle "$vehicle" --explain \
  --out build/demo/example_plan.json --svg build/demo/example_plan.svg
build/release/bin/rowpilot plan --field examples/fields/example_local.geojson --vehicle "$vehicle" --quiet \
  --out build/demo/example_plan.json --svg build/demo/example_plan.png
build/release/bin/rowpilot plan --field examples/fields/jojos_vineyard.geojson --vehicle "$vehicle" \
  --out build/demo/vineyard_plan.json --geojson build/demo/vineyard_plan.geojson --svg build/demo/vineyard_plan.svg
build/release/bin/rowpilot plan --field examples/fields/jojos_vineyard.geojson --vehicle "$vehicle" --quiet \
  --out build/demo/vineyard_plan.json --svg build/demo/vineyard_plan.png
build/release/bin/rowpilot bench --vehicle "$vehicle" --out build/demo/bench.json --plots build/demo/bench
build/release/bin/rowpilot bench --vehicle "$vehicle" --suite paper --plots build/demo/bench
