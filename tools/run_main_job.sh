#!/usr/bin/env bash
# The main job: setup, release build, then the end-to-end run (see README).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
./build/release/tools/xdtool bench --benchmark_min_time=0.2
