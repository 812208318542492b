#!/usr/bin/env bash
# The car packs' whole recipe for one maze: generate car data, train the TDR on
# (x, y, cos psi, sin psi, v), build the graph, train the denoiser, export, then evaluate on the
# five OGBench tasks. Same pipeline and tools as the point maze's reproduce_packs.sh (state_dim 5
# flows through unchanged). Every step's wall time goes to $RUNS/<name>/times.tsv and is printed.
#
# usage: tools/learn/reproduce_car_packs.sh [NAME ...]   (default: carmaze-large-stitch)
#   NAME is carmaze-<maze>-<kind>, e.g. carmaze-giant-stitch
# environment:
#   XDTOOL          xdtool with the sim, learn and eval areas (default build/release/tools/xdtool)
#   RUNS            datasets, checkpoints, logs (default runs/, git-ignored; keep it outside the
#                   work tree, e.g. ~/.cache/xdiffuser/runs, to resume later)
#   DATA            use this dataset instead of generating $RUNS/data/<name>.xdds
#   EPISODES        gen-data rollouts (default 3000: 55-100 CPU s for large/giant stitch)
#   TDR_STEPS       TDR optimiser steps, 64-step targets (default 8000)
#   DENOISER_STEPS  denoiser optimiser steps (default 60000)
#   PACK_DIR        where the pack goes (default packs/car)
#   EVAL_METHODS    methods evaluated at the end (default "xdiffuser graph graph-rs cd"; "" for none)
#   EVAL_SEEDS, EVAL_EPISODES  the evals' --seeds (default 1) and --episodes per task (default 20)
#   RESUME=1        continue training from the checkpoints in $RUNS/<name>/
#   GRAPH_FLAGS     build-graph flags (default "--car-map-check --fixed-alpha"; "" for the TDR-only
#                   graph with the alpha ladder from 24)
# The defaults fit 60 minutes on a 2-core machine with one core for the trainer, from the
# development run's throughput (docs/car.md, "Learning on the car's states"): gen-data ~1 min,
# TDR 8000 steps at ~8.4 steps/s ~16 min, denoiser 60000 steps at ~48 steps per CPU second
# ~21 min, graph and export < 1 min, four evals of 100 episodes a few minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
XDTOOL=${XDTOOL:-build/release/tools/xdtool}
RUNS=${RUNS:-runs}
PACK_DIR=${PACK_DIR:-packs/car}
TDR_STEPS=${TDR_STEPS:-8000}
DENOISER_STEPS=${DENOISER_STEPS:-60000}
EVAL_METHODS=${EVAL_METHODS-xdiffuser graph graph-rs cd}
names=("$@")
[ ${#names[@]} -eq 0 ] && names=(carmaze-large-stitch)
resume=(); [ "${RESUME:-0}" = 1 ] && resume=(--resume)

timed() {  # timed NAME STEP command...
  local name=$1 step=$2; shift 2
  local t0; t0=$(date +%s.%N)
  "$@"
  local dt; dt=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
  printf '%s\t%s\t%.1f\n' "$name" "$step" "$dt" | tee -a "$RUNS/$name/times.tsv"
}

for name in "${names[@]}"; do
  maze=$(echo "$name" | cut -d- -f2); kind=$(echo "$name" | cut -d- -f3)
  run=$RUNS/$name; data=${DATA:-$RUNS/data/$name.xdds}
  mkdir -p "$run" "$RUNS/data" "$PACK_DIR"
  gamma=0.99; [ "$maze" = giant ] && gamma=0.995   # GAS: 0.995 for giant mazes
  [ -f "$data" ] || timed "$name" gen-data "$XDTOOL" gen-data --world car-maze --maze "$maze" --kind "$kind" \
    --episodes "${EPISODES:-3000}" --seed 1 --out "$data"
  timed "$name" train-tdr "$XDTOOL" train-tdr --data "$data" --run "$run" --steps "$TDR_STEPS" --gamma "$gamma" \
    --n-step 64 --progress-every 500 "${resume[@]}"
  # The map-checked graph (docs/car.md): edges whose Reeds-Shepp curve meets a wall are refused
  # offline; alpha 24 fixed (the ladder would climb to 64 for one lone vertex). GRAPH_FLAGS=""
  # builds the TDR-only graph with the alpha ladder instead.
  graph_flags=${GRAPH_FLAGS---car-map-check --fixed-alpha}
  timed "$name" build-graph "$XDTOOL" build-graph --data "$data" --run "$run" --n 2000 --k 30 --alpha 24 $graph_flags
  timed "$name" train-denoiser "$XDTOOL" train-denoiser --data "$data" --run "$run" --steps "$DENOISER_STEPS" \
    --warmup 1000 --lr-final-ratio 0.1 --progress-every 2000 "${resume[@]}"
  pack=$PACK_DIR/$name.xdp
  timed "$name" export "$XDTOOL" export --data "$data" --run "$run" --env "$name" --out "$pack"
  "$XDTOOL" inspect "$pack"
  for method in $EVAL_METHODS; do
    timed "$name" "eval-$method" "$XDTOOL" eval --pack "$pack" --tasks --method "$method" --seeds "${EVAL_SEEDS:-1}" \
      --episodes "${EVAL_EPISODES:-20}" --quiet --json "$run/eval-$method.json" --svg "$run/pictures"
  done
done
