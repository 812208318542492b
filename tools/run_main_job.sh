#!/usr/bin/env bash
# The main job: setup, release build, then plan and execute long-horizon goal reaching in the
# giant maze with the shipped planner pack: the 5 OGBench tasks (noisy start/goal), planned by
# the onboard int8 planner, executed closed loop in the Box2D maze. Prints success and timing,
# writes pictures (SVG + PNG) and a JSON summary to out/main-job/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
pack=packs/pointmaze-giant-stitch.xdp
if [ -f "$pack" ]; then
  ./build/release/tools/xdtool eval --pack "$pack" --tasks --episodes 1 --seeds 1 \
    --svg out/main-job --json out/main-job/result.json
else
  # Until the giant pack is trained and shipped: the maze world end to end with the scripted
  # (map-aware) oracle as controller.
  echo "note: $pack not shipped yet: running the maze-world demo instead"
  ./build/release/tools/xdtool demo --out-dir out/main-job
fi
