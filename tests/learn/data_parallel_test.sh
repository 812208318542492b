#!/usr/bin/env bash
# Data-parallel training (tools/learn/data_parallel.h) on loopback, with real processes:
#   1. train-denoiser and train-tdr with --procs 2 end with the weights of one process trained
#      on the same global batches (within float rounding: the all-reduce sums in another order);
#   2. a 2-rank run repeats bit for bit;
#   3. a rank killed mid-run makes the other exit 1 with an error naming the failure, quickly;
#      a rank that never joins makes rank 0 give up after --dp-timeout;
#   4. inconsistent options are refused.
# usage: data_parallel_test.sh XDTOOL FLOAT_NET_DIFF
set -euo pipefail
xdtool=$1
diff_tool=$2
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
. "$(dirname "$0")/dp_test_lib.sh"
# The denoiser's weights after 40 steps agree to 1e-5 (weights ~0.1; measured 4e-7). The TDR's
# agree to 1e-3: Adam turns its near-zero gradients (rounded differently by the all-reduce) into
# steps of +-lr (3e-4) of either sign (measured 2.1e-4), so its per-step losses are compared too.
tolerance=1e-5
tdr_tolerance=1e-3
small=(--data synthetic:corridor:60 --steps 40 --batch 64 --quiet --checkpoint-every 1000)
# Per-step losses of two progress logs agree to 1e-4 relative, step by step.
same_losses() {
  paste <(grep -o 'loss [0-9.e+-]*' "$1" | cut -d' ' -f2) <(grep -o 'loss [0-9.e+-]*' "$2" | cut -d' ' -f2) |
    awk 'NF != 2 { bad = 1 } NF == 2 { d = $1 - $2; if (d < 0) d = -d; if (d > 1e-4 * ($1 < 0 ? -$1 : $1)) bad = 1; n++ }
         END { printf "%d steps compared\n", n; exit (bad || n == 0) }'
}

echo "-- denoiser: 1 process vs 2 ranks on the same global batch"
"$xdtool" train-denoiser "${small[@]}" --width 64 --blocks 1 --run "$work/d1" >/dev/null
"$xdtool" train-denoiser "${small[@]}" --width 64 --blocks 1 --run "$work/d2" --procs 2 >/dev/null
"$diff_tool" "$work/d1/denoiser.xdfn" "$work/d2/denoiser.xdfn" "$tolerance" || fail "denoiser: 2 ranks differ from 1"
cmp -s "$work/d1/denoiser.xdfn" "$work/d2/denoiser.xdfn" && echo "(bit-identical too)"

echo "-- denoiser: 2 ranks repeat bit for bit"
"$xdtool" train-denoiser "${small[@]}" --width 64 --blocks 1 --run "$work/d3" --procs 2 >/dev/null
cmp "$work/d2/denoiser.xdfn" "$work/d3/denoiser.xdfn" || fail "two 2-rank runs differ"

echo "-- tdr: 1 process vs 2 ranks"
tdr=(--data synthetic:corridor:60 --steps 40 --batch 64 --progress-every 1 --checkpoint-every 1000
     --width 32 --depth 2 --dim 8)
"$xdtool" train-tdr "${tdr[@]}" --run "$work/t1" >"$work/t1.log"
"$xdtool" train-tdr "${tdr[@]}" --run "$work/t2" --procs 2 >"$work/t2.log"
same_losses "$work/t1.log" "$work/t2.log" || fail "tdr: the per-step losses of 2 ranks differ from 1"
"$diff_tool" "$work/t1/tdr.xdfn" "$work/t2/tdr.xdfn" "$tdr_tolerance" || fail "tdr: 2 ranks differ from 1"

echo "-- a rank killed mid-run: the other exits 1 with the reason, within seconds"
port=$((20000 + RANDOM % 20000))
long=(--data synthetic:corridor:60 --steps 100000000 --batch 64 --progress-every 20 --width 64 --blocks 1
      --world-size 2 --master "127.0.0.1:$port" --dp-timeout 30)
rank0_cmd=("$xdtool" train-denoiser "${long[@]}" --rank 0 --run "$work/k0")
rank1_cmd=("$xdtool" train-denoiser "${long[@]}" --rank 1 --run "$work/k1")
check_killed_rank "$work/k" "step" "data-parallel rank 0 of 2" rank0_cmd rank1_cmd

echo "-- a rank that never joins: rank 0 gives up after --dp-timeout"
port=$((20000 + RANDOM % 20000))
start=$SECONDS
status=0
"$xdtool" train-denoiser "${small[@]}" --width 64 --blocks 1 --run "$work/j0" --world-size 2 --rank 0 \
  --master "127.0.0.1:$port" --dp-timeout 3 2>"$work/j0.err" || status=$?
elapsed=$((SECONDS - start))
echo "rank 0 alone: exit $status after ${elapsed} s: $(head -c 300 "$work/j0.err")"
[ "$status" = 1 ] || fail "a lone rank 0 exited $status"
[ "$elapsed" -le 40 ] || fail "a lone rank 0 waited ${elapsed} s (timeout 3 s)"
[ ! -e "$work/j0/denoiser.xdfn" ] || fail "a failed rank wrote outputs"

echo "-- inconsistent options are refused"
expect_status() {
  local want=$1; shift
  local got=0
  "$xdtool" train-denoiser "${small[@]}" --run "$work/bad" "$@" >/dev/null 2>"$work/bad.err" || got=$?
  [ "$got" = "$want" ] || fail "'$*' exited $got, not $want: $(cat "$work/bad.err")"
  echo "'$*' -> $got: $(head -c 160 "$work/bad.err")"
}
expect_status 1 --world-size 2 --rank 2 --master 127.0.0.1:29999
expect_status 1 --world-size 2 --rank 1
expect_status 1 --world-size 2 --rank 0 --master 127.0.0.1:0
expect_status 1 --world-size 2 --rank 0 --master nohost
expect_status 1 --world-size 128 --rank 0 --master 127.0.0.1:29999
expect_status 2 --procs 2 --rank 0
echo "data_parallel: all checks passed"
