#!/usr/bin/env bash
# Data-parallel scaling, side by side in one run: train-denoiser (or train-tdr) for STEPS steps
# on the same data and global batch in three ways, alternating, two rounds:
#   1 process x 1 thread      (OPENBLAS_NUM_THREADS=1): the baseline the processes split;
#   1 process x N BLAS threads (OPENBLAS_NUM_THREADS=N): what a user gets without ranks (the
#                              trainers' default: one LibTorch thread, OpenBLAS on every core);
#   N processes x 1 thread    (--procs N, OPENBLAS_NUM_THREADS=1 each).
# LibTorch's own intra-op threads stay at 1 (--threads 1) throughout: with --threads N its
# OpenMP threads and OpenBLAS's spin against each other (on a loaded 2-core machine 20x slower).
# Prints steps per second (the trainers' own wall time), the final loss, the CPU seconds of the
# whole run (user + sys, all processes) and rank 0's per-stage ms per step (--stage-times:
# wall / process CPU), then the speed-ups of N processes over both baselines. A benchmark: run
# it on an idle machine; on a loaded one compare the CPU figures, not the steps per second.
#
# usage: tools/learn/dp_scaling.sh DATA [STEPS (2000)] [N (2)] [denoiser|tdr]
set -euo pipefail
cd "$(dirname "$0")/../.."
XDTOOL=${XDTOOL:-build/release/tools/xdtool}
data=$1
steps=${2:-2000}
procs=${3:-2}
which=${4:-denoiser}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # run NAME PROCS BLAS_THREADS -> prints "steps_per_s final_loss cpu_s"; stages in NAME.stages
  local name=$1 n=$2 threads=$3
  OPENBLAS_NUM_THREADS=$threads /usr/bin/time -f "%U %S" -o "$work/$name.time" \
    "$XDTOOL" "train-$which" --data "$data" --run "$work/$name" --steps "$steps" --progress-every "$steps" \
    --checkpoint-every "$steps" --procs "$n" --threads 1 --stage-times >"$work/$name.log"
  grep -m1 'stage times' "$work/$name.log" | sed 's/.*(wall ms \/ process CPU ms): //' >"$work/$name.stages"
  local seconds loss cpu
  seconds=$(grep -o '"seconds":[0-9.]*' "$work/$name.log" | cut -d: -f2)
  loss=$(grep -o 'loss [0-9.e+-]*' "$work/$name.log" | tail -1 | cut -d' ' -f2)
  cpu=$(awk '{ print $1 + $2 }' "$work/$name.time")
  awk -v s="$seconds" -v n="$steps" -v l="$loss" -v c="$cpu" 'BEGIN { printf "%.2f %s %.1f\n", n / s, l, c }'
}
show() {  # show LABEL "steps_per_s loss cpu_s" NAME
  read -r rate loss cpu <<<"$2"
  printf "  %-27s %8s steps/s  loss %s  CPU %6s s  stages: %s\n" "$1" "$rate" "$loss" "$cpu" "$(cat "$work/$3.stages")"
}
printf "train-%s, %s steps, data %s, %s cores, load %s\n" "$which" "$steps" "$data" "$(nproc)" \
  "$(cut -d' ' -f1-3 /proc/loadavg)"
declare -a one wide many
for round in 1 2; do
  one+=("$(run "one-$round" 1 1)")
  wide+=("$(run "wide-$round" 1 "$procs")")
  many+=("$(run "many-$round" "$procs" 1)")
  printf "round %d:\n" "$round"
  show "1 process x 1 thread" "${one[-1]}" "one-$round"
  show "1 process x $procs BLAS threads" "${wide[-1]}" "wide-$round"
  show "$procs processes x 1 thread" "${many[-1]}" "many-$round"
done
rate() { echo "${1%% *}"; }
awk -v a="$(rate "${one[0]}")" -v b="$(rate "${one[1]}")" -v w="$(rate "${wide[0]}")" -v x="$(rate "${wide[1]}")" \
  -v c="$(rate "${many[0]}")" -v d="$(rate "${many[1]}")" -v n="$procs" 'BEGIN {
    printf "speed-up of %d processes (mean of two rounds): %.2fx over 1 process x 1 thread, %.2fx over 1 process x %d BLAS threads\n",
      n, (c + d) / (a + b), (c + d) / (w + x), n }'
