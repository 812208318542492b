#!/usr/bin/env bash
# Data-parallel scaling, side by side in one run: train-denoiser (or train-tdr) for STEPS steps
# on the same data and global batch with 1 process and with --procs N, alternating twice, and
# prints steps per second (from the trainers' own wall time), the final loss of each, and the
# speed-up. A benchmark: run it on an idle machine.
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
run() {  # run NAME PROCS -> prints "steps_per_s final_loss"
  local name=$1 n=$2
  "$XDTOOL" "train-$which" --data "$data" --run "$work/$name" --steps "$steps" --progress-every "$steps" \
    --checkpoint-every "$steps" --procs "$n" >"$work/$name.log"
  local seconds loss
  seconds=$(grep -o '"seconds":[0-9.]*' "$work/$name.log" | cut -d: -f2)
  loss=$(grep -o 'loss [0-9.e+-]*' "$work/$name.log" | tail -1 | cut -d' ' -f2)
  awk -v s="$seconds" -v n="$steps" -v l="$loss" 'BEGIN { printf "%.2f %s\n", n / s, l }'
}
printf "train-%s, %s steps, data %s\n" "$which" "$steps" "$data"
declare -a one many
for round in 1 2; do
  one+=("$(run "one-$round" 1)")
  many+=("$(run "many-$round" "$procs")")
  printf "round %d: 1 process %s steps/s (loss %s); %d processes %s steps/s (loss %s)\n" "$round" \
    "${one[-1]% *}" "${one[-1]#* }" "$procs" "${many[-1]% *}" "${many[-1]#* }"
done
awk -v a="${one[0]% *}" -v b="${one[1]% *}" -v c="${many[0]% *}" -v d="${many[1]% *}" -v n="$procs" \
  'BEGIN { printf "speed-up of %d processes over 1 (mean of two rounds): %.2fx\n", n, (c + d) / (a + b) }'
