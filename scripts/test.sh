#!/usr/bin/env bash
# Sets up (Debian packages), builds and runs the whole test suite:
#   0. the format of every C/C++ file (clang-format, before any build) and,
#      once the ci preset is built, clang-tidy on the lines the last commit
#      changed (scripts/lint.sh; ROWPILOT_LINT_BASE picks another base);
#   1. the "ci" preset: optimised with assertions, warnings as errors, every test;
#   2. the "asan" preset: the same tests under AddressSanitizer + UBSan;
#   3. bounded libFuzzer runs of the wire-protocol decoder and of the field
#      and vehicle loaders (fails on any crash);
#   4. a short run of the Google Benchmarks (reported, never a pass/fail gate).
# Before them, the layering check; after the ci tests, `cmake --install` into
# build/install and examples/cpp built and run against the installed package.
# ccache and Ninja keep repeated runs fast. ROWPILOT_SKIP_ASAN=1 skips step 2.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh

# One compiler cache for every checkout of the project, wherever it is.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
stage() { echo "== [$((SECONDS / 60))m$((SECONDS % 60))s] $*"; }

stage "layers: every #include follows ARCHITECTURE.md"
bash scripts/check_layers.sh
stage "format: clang-format over every C/C++ file"
bash scripts/lint.sh format

jobs=$(nproc)
for preset in ci $([[ ${ROWPILOT_SKIP_ASAN:-0} == 1 ]] || echo asan); do
  stage "configure + build: $preset"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  if [[ $preset == ci ]]; then
    stage "lint: clang-tidy on the lines changed since ${ROWPILOT_LINT_BASE:-HEAD~1}"
    bash scripts/lint.sh tidy
  fi
  stage "test: $preset"
  ctest --preset "$preset" -j "$jobs"
  if [[ $preset == ci ]]; then
    # The package as another project uses it: installed into a prefix,
    # examples/cpp built against it with find_package(rowpilot), and run.
    stage "install + examples/cpp against the installed package"
    rm -rf build/install build/examples
    cmake --install build/ci --prefix "$PWD/build/install" >/dev/null
    cmake -S examples/cpp -B build/examples -G Ninja -DCMAKE_PREFIX_PATH="$PWD/build/install" \
      -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null
    cmake --build build/examples -j "$jobs"
    build/examples/plan_field examples/fields/example_local.geojson examples/vehicles/paper_prototype.yaml build/examples/plan.json
    build/examples/follow_plan build/examples/plan.json examples/vehicles/paper_prototype.yaml
    build/examples/stream_plan build/examples/plan.json examples/vehicles/paper_prototype.yaml --emulate 3
    build/install/bin/rowpilot --version
    # The Python package: pytest against the build tree, then an import of the installed one.
    stage "python: pytest (tests/python) with Debian's python3"
    # On every core when pytest-xdist is there (setup.sh installs it).
    parallel=()
    if /usr/bin/python3 -c "import xdist" 2>/dev/null; then parallel=(-n "$jobs"); fi
    ROWPILOT_PYTHON_DIR="$PWD/build/ci/python" /usr/bin/python3 -m pytest -q "${parallel[@]}" tests/python
    site=$(echo build/install/lib/python3.*/dist-packages)
    PYTHONPATH="$PWD/$site" /usr/bin/python3 -c "import rowpilot; print('installed python package:', rowpilot.__file__, rowpilot.Vehicle.paper_prototype())"
  fi
done

# Runs a fuzzer with its whole log in build/fuzz/<name>.log: its last lines
# when it passes; when it fails, the crash report (from the sanitizer's or
# libFuzzer's first error line on) and the path of the input that crashed.
fuzz() {
  local name=$1 log=build/fuzz/$1.log
  shift
  if "$@" > "$log" 2>&1; then
    tail -n 5 "$log"
    return 0
  fi
  echo "fuzz: $name failed (the whole log: $log); its crash:" >&2
  if grep -qE '^==[0-9]+==ERROR|deadly signal|runtime error:|^SUMMARY' "$log"; then
    sed -n -E '/^==[0-9]+==ERROR|deadly signal|runtime error:/,$p' "$log" | head -n 120 >&2
  else
    tail -n 60 "$log" >&2
  fi
  return 1
}

# Fuzzers run side by side, two at a time: each is one process on one core.
fuzz_seconds=${ROWPILOT_FUZZ_SECONDS:-30}

stage "fuzz builds: the wire-protocol decoder and the firmware core (clang, single files), the loaders (fuzz preset)"
mkdir -p build/fuzz/corpus build/fuzz/core_corpus
clang++-14 -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -I link/protocol/include tests/link/protocol_fuzz.cpp -o build/fuzz/protocol_fuzz &
protocol_build=$!
clang++-14 -std=c++14 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -I link/protocol/include -I firmware/core tests/firmware/firmware_core_fuzz.cpp -o build/fuzz/firmware_core_fuzz
wait "$protocol_build"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$jobs"

stage "fuzz: the wire-protocol decoder and the firmware core (frames, time, encoders, E-stop; its safety invariants), libFuzzer + ASan + UBSan, ${fuzz_seconds} s each, side by side"
# The protocol seeded with the documented test vectors; new inputs go to build/fuzz/corpus.
fuzz protocol_fuzz build/fuzz/protocol_fuzz -max_total_time="$fuzz_seconds" -max_len=512 -print_final_stats=1 \
  build/fuzz/corpus tests/link/fuzz_corpus &
first=$!
fuzz firmware_core_fuzz build/fuzz/firmware_core_fuzz -max_total_time="$fuzz_seconds" -max_len=2048 -print_final_stats=1 \
  build/fuzz/core_corpus || fuzz_failed=1
wait "$first" || fuzz_failed=1

stage "fuzz: the field and vehicle loaders and the pose and obstacle datagrams, libFuzzer + ASan + UBSan, ${fuzz_seconds} s each, two at a time"
# Seeded with the real files of examples/ (the small ones: libFuzzer's input
# length follows its largest seed); new inputs go to build/fuzz/<target>.
mkdir -p build/fuzz/fields build/fuzz/vehicles build/fuzz/poses
cp examples/fields/example_local.geojson examples/fields/fields2cover_test.json examples/fields/example_de_nrw.json \
  examples/fields/ee_field_103.wkt examples/fields/TASKDATA.XML build/fuzz/fields/
cp examples/vehicles/*.yaml build/fuzz/vehicles/
printf '12.503 -3.250 1.5708' > build/fuzz/poses/text
printf '$GNHDT,30.000,T*18\r\n$GNGGA,123519.00,5100.0000,N,00700.0000,E,4,14,0.7,45.0,M,20.0,M,1.0,0001*66\r\n' > build/fuzz/poses/nmea
printf 'disc dog 12.5 3.25 0.4 life=5\npolygon trailer 0 0 4 0 4 2.5 0 2.5 height=1.8\nclear post-3' > build/fuzz/poses/obstacles
fuzz field_fuzz build/fuzz/bin/field_fuzz -max_total_time="$fuzz_seconds" -max_len=20000 -print_final_stats=1 \
  build/fuzz/fields &
first=$!
fuzz vehicle_fuzz build/fuzz/bin/vehicle_fuzz -max_total_time="$fuzz_seconds" -max_len=8192 -print_final_stats=1 \
  build/fuzz/vehicles || fuzz_failed=1
fuzz pose_fuzz build/fuzz/bin/pose_fuzz -max_total_time="$fuzz_seconds" -max_len=512 -print_final_stats=1 \
  build/fuzz/poses || fuzz_failed=1
wait "$first" || fuzz_failed=1
if [[ ${fuzz_failed:-0} == 1 ]]; then
  echo "fuzz: a fuzzer failed (its crash is above)" >&2
  exit 1
fi

stage "benchmarks (build/ci, short run; targets in bench/README.md)"
build/ci/bin/bench_kinematics --benchmark_min_time=0.05
build/ci/bin/bench_maps --benchmark_min_time=0.05
build/ci/bin/bench_link --benchmark_min_time=0.05
build/ci/bin/bench_planner --benchmark_min_time=0.05
build/ci/bin/bench_smoother --benchmark_min_time=0.05
build/ci/bin/bench_tracker --benchmark_min_time=0.05
# The Python package's calls from an embedded interpreter (when the package is built).
if [[ -x build/ci/bin/bench_python ]]; then
  build/ci/bin/bench_python --benchmark_min_time=0.05
fi
# The firmware's edge budget in simavr (when the firmware-in-the-loop harness is built).
if [[ -x build/ci/bin/bench_firmware ]]; then
  build/ci/bin/bench_firmware --benchmark_filter='steering:1'
fi
stage "done"
