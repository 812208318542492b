#!/usr/bin/env bash
# Data-parallel distillation (xdtool distill over tools/learn/data_parallel.h) on loopback, with
# real processes, on a tiny teacher pack trained here on the synthetic corridor (8 DDIM steps,
# distilled 8 -> 4 -> 2):
#   1. --procs 2 ends with the student of one process on the same global batches (within float
#      rounding), and the same exit status and pack;
#   2. two 2-rank runs repeat bit for bit; rank 1 (own --run and --out) writes nothing;
#   3. a run stopped mid-round (--stop-after) and resumed gives the same student with 1 rank,
#      with 2 ranks, and with 2 ranks resuming 1 rank's checkpoint; ranks resuming different
#      checkpoints are refused;
#   4. a rank killed mid-run makes the other exit 1 with an error naming the failure, quickly.
# usage: distill_data_parallel_test.sh XDTOOL FLOAT_NET_DIFF
set -euo pipefail
xdtool=$1
diff_tool=$2
# Bit-for-bit repeats need the same BLAS thread count too (OpenBLAS's split changes the float
# rounding); --procs would pick cores / ranks, the hand-started ranks OpenBLAS's default.
export OPENBLAS_NUM_THREADS=1
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
. "$(dirname "$0")/dp_test_lib.sh"
# The student's weights (~0.15) after 2 rounds of 20 steps agree to 1e-5 (measured 1.5e-8; one
# Adam step at lr 1e-4 moves a weight by up to 1e-4).
tolerance=1e-5
data=synthetic:corridor:60

echo "-- a tiny teacher pack (8 DDIM steps)"
"$xdtool" train-tdr --data "$data" --run "$work/teacher" --steps 200 --batch 64 --width 32 --depth 2 --dim 8 \
  --quiet >/dev/null
"$xdtool" build-graph --data "$data" --run "$work/teacher" --n 200 --k 10 >/dev/null
"$xdtool" train-denoiser --data "$data" --run "$work/teacher" --steps 100 --batch 64 --width 64 --blocks 1 \
  --quiet >/dev/null
"$xdtool" export --data "$data" --run "$work/teacher" --out "$work/teacher.xdp" --ddim 8 >/dev/null
base=(distill --pack "$work/teacher.xdp" --data "$data" --steps 2 --batch 64 --checkpoint-every 7
      --write-on-parity-miss)
distill=("${base[@]}" --round-steps 20 --progress-every 1)
# Per-step losses of two progress logs agree to 1e-4 relative, step by step.
same_losses() {
  paste <(grep -o 'loss [0-9.e+-]*' "$1" | cut -d' ' -f2) <(grep -o 'loss [0-9.e+-]*' "$2" | cut -d' ' -f2) |
    awk 'NF != 2 { bad = 1 } NF == 2 { d = $1 - $2; if (d < 0) d = -d; if (d > 1e-4 * ($1 < 0 ? -$1 : $1)) bad = 1; n++ }
         END { printf "%d steps compared\n", n; exit (bad || n == 0) }'
}
# Runs a command, records its exit status in the named variable (set -e would stop at 3).
run_status() {
  local -n into=$1; shift
  into=0
  "$@" || into=$?
}

echo "-- 1 process vs 2 ranks on the same global batch"
run_status s1 "$xdtool" "${distill[@]}" --run "$work/d1" --out "$work/d1.xdp" >"$work/d1.log" 2>&1
run_status s2 "$xdtool" "${distill[@]}" --run "$work/d2" --out "$work/d2.xdp" --procs 2 >"$work/d2.log" 2>&1
echo "exit status: 1 process $s1, 2 ranks $s2 (0: parity passed, 3: missed, written anyway)"
[ "$s1" = 0 ] || [ "$s1" = 3 ] || { cat "$work/d1.log" >&2; fail "1 process exited $s1"; }
[ "$s2" = "$s1" ] || { cat "$work/d2.log" >&2; fail "2 ranks exited $s2, 1 process $s1"; }
same_losses "$work/d1.log" "$work/d2.log" || fail "the per-step losses of 2 ranks differ from 1"
"$diff_tool" "$work/d1/student.xdfn" "$work/d2/student.xdfn" "$tolerance" || fail "2 ranks' student differs from 1's"
[ -s "$work/d2.xdp" ] || fail "the 2-rank run wrote no pack"
cmp -s "$work/d1.xdp" "$work/d2.xdp" && echo "(the packs are byte-identical)"

echo "-- 2 ranks repeat bit for bit; only rank 0 writes"
port=$((20000 + RANDOM % 20000))
ranks=(--world-size 2 --master "127.0.0.1:$port" --quiet)
"$xdtool" "${distill[@]}" "${ranks[@]}" --rank 1 --run "$work/e1" --out "$work/e1.xdp" >/dev/null 2>&1 &
rank1=$!
run_status s3 "$xdtool" "${distill[@]}" "${ranks[@]}" --rank 0 --run "$work/e0" --out "$work/e0.xdp" \
  >/dev/null 2>"$work/e0.err"
wait $rank1 || fail "rank 1 of the repeat failed"
[ "$s3" = "$s1" ] || { cat "$work/e0.err" >&2; fail "the repeat exited $s3"; }
cmp "$work/d2/student.xdfn" "$work/e0/student.xdfn" || fail "two 2-rank runs differ"
cmp "$work/d2.xdp" "$work/e0.xdp" || fail "two 2-rank runs wrote different packs"
[ ! -e "$work/e1.xdp" ] && [ ! -e "$work/e1/distill.ckpt" ] && [ ! -e "$work/e1/student.xdfn" ] ||
  fail "rank 1 wrote outputs"

echo "-- stopped mid-round (--stop-after 25: round 2, step 5) and resumed"
piece() {  # piece DIR [launch options...]: stop after 25 steps, then resume to the end
  local dir=$1; shift
  "$xdtool" "${distill[@]}" --run "$dir" --out "$dir.xdp" --stop-after 25 "$@" >"$dir.stop.log" 2>&1 ||
    fail "$dir: the stopped piece failed: $(cat "$dir.stop.log")"
  grep -q "stopped at round 2 step 5" "$dir.stop.log" || fail "$dir: no stop at round 2 step 5"
  [ ! -e "$dir.xdp" ] || fail "$dir: a stopped run wrote the pack"
}
resume() {  # resume DIR [launch options...]
  local dir=$1; shift
  local s=0
  "$xdtool" "${distill[@]}" --run "$dir" --out "$dir.xdp" --resume "$@" >"$dir.log" 2>&1 || s=$?
  [ "$s" = 0 ] || [ "$s" = 3 ] || fail "$dir: the resume exited $s: $(cat "$dir.log")"
}
piece "$work/p1" && resume "$work/p1"
piece "$work/p2" --procs 2 && resume "$work/p2" --procs 2
piece "$work/p12" && resume "$work/p12" --procs 2
"$diff_tool" "$work/p1/student.xdfn" "$work/p2/student.xdfn" "$tolerance" || fail "2 ranks resumed differ from 1"
"$diff_tool" "$work/p1/student.xdfn" "$work/p12/student.xdfn" "$tolerance" ||
  fail "2 ranks resuming 1 rank's checkpoint differ from 1"

echo "-- ranks resuming different checkpoints are refused"
piece "$work/q0"
port=$((20000 + RANDOM % 20000))
ranks=(--world-size 2 --master "127.0.0.1:$port" --dp-timeout 30 --resume)
mkdir -p "$work/q1"  # rank 1's run directory has no checkpoint: it would start at round 1, step 0
"$xdtool" "${distill[@]}" "${ranks[@]}" --rank 1 --run "$work/q1" --out "$work/q1.xdp" >/dev/null 2>&1 &
rank1=$!
run_status s4 "$xdtool" "${distill[@]}" "${ranks[@]}" --rank 0 --run "$work/q0" --out "$work/q0.xdp" \
  >/dev/null 2>"$work/q0.err"
wait $rank1 && fail "rank 1 accepted a start that differs from rank 0's"
echo "rank 0: exit $s4: $(head -c 300 "$work/q0.err")"
[ "$s4" = 1 ] || fail "rank 0 exited $s4 on differing checkpoints"
grep -q "differs between ranks" "$work/q0.err" || fail "the refusal does not say why"
[ ! -e "$work/q0.xdp" ] || fail "a refused run wrote the pack"

echo "-- a rank killed mid-run: the other exits 1 with the reason, within seconds"
port=$((20000 + RANDOM % 20000))
long=("${base[@]}" --round-steps 100000000 --progress-every 20 --world-size 2 --master "127.0.0.1:$port"
      --dp-timeout 30)
rank0_cmd=("$xdtool" "${long[@]}" --rank 0 --run "$work/k0" --out "$work/k0.xdp")
rank1_cmd=("$xdtool" "${long[@]}" --rank 1 --run "$work/k1" --out "$work/k1.xdp")
check_killed_rank "$work/k" "loss" "distill: data-parallel rank 0 of 2" rank0_cmd rank1_cmd
[ ! -e "$work/k0.xdp" ] || fail "a failed run wrote the pack"
echo "distill_data_parallel: all checks passed"
