#!/usr/bin/env bash
# Reproduces the shipped planner packs end to end: generate data, train the TDR, build the
# graph, train the denoiser, export. One maze/dataset at a time (a 2-core machine). Every
# step's wall time goes to $RUNS/<name>/times.tsv and is printed.
#
# usage: tools/learn/reproduce_packs.sh [NAME ...]    (default: all five)
#   NAME is pointmaze-<maze>-<kind>, e.g. pointmaze-giant-stitch, or drone-bridge-s1 (the drone
#   inspection pack: bridge seed 1, 6-D (p, v) states, written to packs/drone/)
# environment:
#   XDTOOL          xdtool with the sim and learn areas (default build/release/tools/xdtool)
#   XDTOOL_SIM      xdtool used for gen-data only (default $XDTOOL)
#   RUNS            where datasets, checkpoints and logs go (default runs/, git-ignored; keep
#                   it outside the work tree, e.g. ~/.cache/xdiffuser/runs, to resume later)
#   TDR_STEPS       TDR optimiser steps (default per maze: medium 5000, large 5000, giant 10000, explore 20000,
#                   with 64-step targets; HILP/GAS: 1M one-step)
#   TDR_LATE_STEPS  further steps resumed at gamma 0.999 (default: large 3000, giant 4000,
#                   medium 0, explore 20000): far distances stop saturating at 1/(1 - gamma)
#   N_STEP_EXPLORE  the explore TDRs' n-step horizon (default 8)
#   N_STEP          the TDR's n-step horizon (default 64; 1 = HILP's one-step target)
#   DENOISER_STEPS  denoiser optimiser steps (default 60000, explore 70000; CompDiffuser uses 2M)
#   INIT_FROM_PACK=1 start the denoiser from the current packs/<name>.xdp (dequantized) when
#                   there is no checkpoint, so DENOISER_STEPS continue its training
#   RESUME=1        continue training from the checkpoints in $RUNS/<name>/
#   FLOAT_WEIGHTS=1 also store float weights in the packs (for onboard float-vs-int8 speed)
# Training continues from checkpoints with RESUME=1 after an interruption.
# The shipped stitch packs came from
#   RUNS=~/.cache/xdiffuser/runs INIT_FROM_PACK=1 DENOISER_STEPS=0 tools/learn/reproduce_packs.sh \
#     pointmaze-medium-stitch pointmaze-large-stitch pointmaze-giant-stitch
# (the denoisers are the earlier packs', carried over dequantized), then re-exported at the
# exporter's pace percentile 2. The explore packs: their denoisers were trained 60000 steps
# further from the packs' (10000) on a run directory that `xdtool unpack --pack packs/NAME.xdp
# --run RUNS/NAME` filled, the equivalent of
#   RUNS=... INIT_FROM_PACK=1 DENOISER_STEPS=60000 tools/learn/reproduce_packs.sh pointmaze-giant-explore
# then their TDRs retrained with this script's explore recipe (n <= 8, 20000 + 20000 steps at
# gamma 0.999), the graphs rebuilt and the packs exported with those denoisers. The medium- and
# large-stitch denoisers were then trained 120000 steps further the same way (unpack, build-graph
# on the pack's TDR, train-denoiser --init-from-pack --steps 120000 --warmup 1000
# --lr-final-ratio 0.1, export; 1183 s / 826 s), the equivalent of INIT_FROM_PACK=1
# DENOISER_STEPS=120000 with the TDR kept.
set -euo pipefail
cd "$(dirname "$0")/../.."
XDTOOL=${XDTOOL:-build/release/tools/xdtool}
XDTOOL_SIM=${XDTOOL_SIM:-$XDTOOL}
RUNS=${RUNS:-runs}
N_STEP=${N_STEP:-64}
[ -n "${DENOISER_STEPS:-}" ] && DENOISER_STEPS_SET=1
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
  local dt; dt=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
  printf '%s\t%s\t%.1f\n' "$name" "$step" "$dt" | tee -a "$RUNS/$name/times.tsv"
}

drone_pack() {  # drone_pack NAME: the paper's drone recipe, same pipeline, 6-D states
  local name=$1 run=$RUNS/$1 data=$RUNS/data/$1.xdds
  mkdir -p "$run" "$RUNS/data" packs/drone
  [ -f "$data" ] || timed "$name" gen-data "$XDTOOL_SIM" gen-data --world drone-bridge --bridge-seed 1 --seed 1 \
    --out "$data"
  timed "$name" train-tdr "$XDTOOL" train-tdr --data "$data" --run "$run" --steps "${TDR_STEPS:-6000}" --gamma 0.99 \
    --n-step "$N_STEP" --progress-every 1000 "${resume[@]}"
  # 3000 vertices: viewpoints need graph vertices near every part of the bridge; k 15 keeps the
  # pack at 1.8 MB with the same survey coverage as k 30 (2.2 MB). (`--spread 0.8` raised
  # coverage but also contact; not shipped yet, docs/inspection.md.)
  timed "$name" build-graph "$XDTOOL" build-graph --data "$data" --run "$run" --n 3000 --k 15 --alpha 8
  timed "$name" train-denoiser "$XDTOOL" train-denoiser --data "$data" --run "$run" --steps "$DENOISER_STEPS" \
    --warmup 1000 --lr-final-ratio 0.1 --progress-every 2000 "${resume[@]}"
  # Post-training quantization leaves the 446-input denoiser's int8 error at 0.092 (above the
  # 5 % parity budget): 3000 quantization-aware steps from the exported pack, towards its own
  # float output, bring it to 0.025 (docs/inspection.md), in a run directory of their own.
  # 99.99th-percentile calibration throughout; pace percentile 10 (the maze packs use 2): the
  # surveys were measured at this pace.
  local export_flags=(--env "$name" --segments 3 --activation-percentile 99.99 --pace-percentile 10)
  timed "$name" export "$XDTOOL" export --data "$data" --run "$run" "${export_flags[@]}" --out "$run/pre-qat.xdp"
  local qat=$RUNS/$name-qat
  mkdir -p "$qat" && cp "$run/tdr.xdfn" "$run/graph.xdg" "$qat/"
  timed "$name" train-denoiser-qat "$XDTOOL" train-denoiser --data "$data" --run "$qat" \
    --init-from-pack "$run/pre-qat.xdp" --quant-aware --qat-teacher --qat-percentile 99.99 --qat-range-every 250 \
    --qat-consistency 100 --steps 3000 --lr 2e-5 --lr-final-ratio 0.1 --progress-every 500 "${resume[@]}"
  timed "$name" export-qat "$XDTOOL" export --data "$data" --run "$qat" "${export_flags[@]}" \
    --out "packs/drone/$name.xdp" "${float[@]}"
  "$XDTOOL" inspect "packs/drone/$name.xdp"
}

for name in "${names[@]}"; do
  if [ "${name%%-*}" = drone ]; then drone_pack "$name"; continue; fi
  maze=$(echo "$name" | cut -d- -f2); kind=$(echo "$name" | cut -d- -f3)
  run=$RUNS/$name; data=$RUNS/data/$name.xdds
  mkdir -p "$run" "$RUNS/data" packs packs/teachers
  # The giant stitch pack ships as a 4-step student of its 20-step teacher (distilled below);
  # the teacher is kept in packs/teachers/.
  trained=packs/$name.xdp; [ "$name" = pointmaze-giant-stitch ] && trained=packs/teachers/$name.xdp
  init=(); [ "${INIT_FROM_PACK:-0}" = 1 ] && [ -f "$trained" ] && init=(--init-from-pack "$trained")
  gamma=0.99; [ "$maze" = giant ] && gamma=0.995   # GAS: 0.995 for giant mazes
  n_step=$N_STEP
  case $maze-$kind in
    medium-*) tdr=5000 late=0 ;;
    # Random walks: short n-step targets (n <= 64 carries a walk's long way round) and half the
    # steps at gamma 0.999 (docs/learning.md: Spearman 0.940 / 0.913).
    *-explore) tdr=20000 late=20000 n_step=${N_STEP_EXPLORE:-8} ;;
    large-*) tdr=5000 late=3000 ;;
    *) tdr=10000 late=4000 ;;
  esac
  tdr=${TDR_STEPS:-$tdr}; late=${TDR_LATE_STEPS:-$late}
  denoiser_steps=$DENOISER_STEPS
  [ "$kind" = explore ] && [ -z "${DENOISER_STEPS_SET:-}" ] && denoiser_steps=${DENOISER_STEPS_EXPLORE:-70000}
  [ -f "$data" ] || timed "$name" gen-data "$XDTOOL_SIM" gen-data --maze "$maze" --kind "$kind" --seed 1 --out "$data"
  timed "$name" train-tdr "$XDTOOL" train-tdr --data "$data" --run "$run" --steps "$tdr" --gamma "$gamma" \
    --n-step "$n_step" --progress-every 1000 "${resume[@]}"
  if [ "$late" -gt 0 ]; then
    timed "$name" train-tdr-late "$XDTOOL" train-tdr --data "$data" --run "$run" --steps "$((tdr + late))" \
      --gamma 0.999 --n-step "$n_step" --progress-every 1000 --resume
  fi
  # alpha: the ladder from 8, except large explore (its ladder stops at 10, where plans take
  # 1.52x the optimum; 20 gives 1.44x at the same success, docs/learning.md).
  graph_alpha=(--alpha 8); [ "$maze-$kind" = large-explore ] && graph_alpha=(--alpha 20 --fixed-alpha)
  timed "$name" build-graph "$XDTOOL" build-graph --data "$data" --run "$run" --n 2000 --k 30 "${graph_alpha[@]}"
  timed "$name" train-denoiser "$XDTOOL" train-denoiser --data "$data" --run "$run" --steps "$denoiser_steps" \
    --warmup 1000 --lr-final-ratio 0.1 --progress-every 2000 "${resume[@]}" "${init[@]}"
  timed "$name" export "$XDTOOL" export --data "$data" --run "$run" --env "$name" --out "$trained" "${float[@]}"
  if [ "$trained" != "packs/$name.xdp" ]; then
    # Three halving rounds (20 -> 10 -> 5 -> 4 steps) of 12000 steps, the classifier-free
    # guidance folded in; waypoint guidance eta 1.0 stored in the sampler (docs/learning.md:
    # at the teachers' 0.8 the student drives 2.8 % longer, at 1.0 as long as its teacher).
    timed "$name" distill "$XDTOOL" distill --pack "$trained" --data "$data" --steps 4 --round-steps 12000 \
      --guidance-scale 1.0 --run "$RUNS/distill-$name" --out "packs/$name.xdp" "${resume[@]}"
  fi
  if [ "$name" = pointmaze-medium-stitch ]; then
    # The firmware's real-time medium option, packs/students/: two halving rounds (20 -> 10 -> 5
    # steps) of 12000 steps, eta 0.9 (docs/learning.md: xdiffuser as the teacher, cd 2.9 points
    # below it, so the default medium pack stays the teacher).
    mkdir -p packs/students
    timed "$name" distill "$XDTOOL" distill --pack "$trained" --data "$data" --steps 5 --round-steps 12000 \
      --guidance-scale 0.9 --run "$RUNS/distill-$name-s5" --out "packs/students/$name.xdp" "${resume[@]}"
  fi
  "$XDTOOL" inspect "packs/$name.xdp"
done
