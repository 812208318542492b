#!/usr/bin/env bash
# Reproduces the shipped planner packs end to end: generate data, train the TDR, build the
# graph, train the denoiser, export. One maze/dataset at a time (a 2-core machine). Every
# step's wall time goes to runs/<name>/times.tsv and is printed.
#
# usage: tools/learn/reproduce_packs.sh [NAME ...]    (default: all five)
#   NAME is pointmaze-<maze>-<kind>, e.g. pointmaze-giant-stitch
# environment:
#   XDTOOL          xdtool with the sim and learn areas (default build/release/tools/xdtool)
#   XDTOOL_SIM      xdtool used for gen-data only (default $XDTOOL)
#   TDR_STEPS       TDR optimiser steps (default 20000; the HILP/GAS papers use 1M)
#   DENOISER_STEPS  denoiser optimiser steps (default 60000; CompDiffuser uses 2M)
#   RESUME=1        continue training from the checkpoints in runs/<name>/
#   FLOAT_WEIGHTS=1 also store float weights in the packs (for onboard float-vs-int8 speed)
# Training continues from checkpoints with RESUME=1 after an interruption.
set -euo pipefail
cd "$(dirname "$0")/../.."
XDTOOL=${XDTOOL:-build/release/tools/xdtool}
XDTOOL_SIM=${XDTOOL_SIM:-$XDTOOL}
TDR_STEPS=${TDR_STEPS:-20000}
DENOISER_STEPS=${DENOISER_STEPS:-60000}
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  names=(pointmaze-giant-stitch pointmaze-large-stitch pointmaze-medium-stitch
         pointmaze-giant-explore pointmaze-large-explore)
fi
resume=(); [ "${RESUME:-0}" = 1 ] && resume=(--resume)
float=(); [ "${FLOAT_WEIGHTS:-0}" = 1 ] && float=(--float-weights)

timed() {  # timed NAME STEP command...
  local name=$1 step=$2; shift 2
  local t0; t0=$(date +%s.%N)
  "$@"
  local dt; dt=$(echo "$(date +%s.%N) - $t0" | bc)
  printf '%s\t%s\t%.1f\n' "$name" "$step" "$dt" | tee -a "runs/$name/times.tsv"
}

for name in "${names[@]}"; do
  maze=$(echo "$name" | cut -d- -f2); kind=$(echo "$name" | cut -d- -f3)
  run=runs/$name; data=runs/data/$name.xdds
  mkdir -p "$run" runs/data packs
  gamma=0.99; [ "$maze" = giant ] && gamma=0.995   # GAS: 0.995 for giant mazes
  [ -f "$data" ] || timed "$name" gen-data "$XDTOOL_SIM" gen-data --maze "$maze" --kind "$kind" --seed 1 --out "$data"
  timed "$name" train-tdr "$XDTOOL" train-tdr --data "$data" --run "$run" --steps "$TDR_STEPS" --gamma "$gamma" \
    --progress-every 1000 "${resume[@]}"
  timed "$name" build-graph "$XDTOOL" build-graph --data "$data" --run "$run" --n 2000 --k 30 --alpha 8
  timed "$name" train-denoiser "$XDTOOL" train-denoiser --data "$data" --run "$run" --steps "$DENOISER_STEPS" \
    --progress-every 2000 "${resume[@]}"
  timed "$name" export "$XDTOOL" export --data "$data" --run "$run" --env "$name" --out "packs/$name.xdp" "${float[@]}"
  "$XDTOOL" inspect "packs/$name.xdp"
done
