#!/usr/bin/env bash
# `xdtool probe-denoiser` (the architecture probe, docs/learning.md) on a small medium-maze
# dataset, a few seconds per architecture. What must hold whatever the training reached: the
# TSV has one row per measurement with the declared columns, the data's own segments never
# enter a wall (the metric's floor is 0: the map and the data agree), the rates are shares in
# [0, 1], an untrained-ish net is not already perfect, and bad options are refused.
# usage: probe_denoiser_test.sh XDTOOL
set -u
xdtool="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fails=0
check() {  # check WHAT CONDITION...
  local what="$1"; shift
  if "$@"; then echo "PASS $what"; else echo "FAIL $what"; fails=1; fi
}
"$xdtool" gen-data --maze medium --kind stitch --seed 3 --episodes 200 --out "$work/d.xdds" >/dev/null 2>&1 ||
  { echo "FAIL gen-data"; exit 1; }
for arch in mlp tcn; do
  "$xdtool" probe-denoiser --data "$work/d.xdds" --maze medium --arch $arch --run "$work/$arch" \
    --out "$work/$arch.tsv" --seconds 4 --eval-every 2 --pairs 32 --width 64 --blocks 1 --channels 8 \
    --tcn-blocks 2 >/dev/null
  check "$arch: exits 0" test $? = 0
  check "$arch: header and two or three rows" \
    awk -F'\t' 'NR == 1 { ok = ($1 == "arch" && $7 == "wall_all" && $10 == "data_wall") } END { exit !(ok && NR >= 3 && NR <= 4) }' "$work/$arch.tsv"
  check "$arch: the data's own segments never enter a wall" \
    awk -F'\t' 'NR > 1 && $10 != 0 { bad = 1 } END { exit bad }' "$work/$arch.tsv"
  check "$arch: shares in [0, 1], steps increasing" \
    awk -F'\t' 'NR > 1 { if ($7 < 0 || $7 > 1 || $8 < 0 || $8 > 1 || $5 <= last) bad = 1; last = $5 } END { exit bad }' "$work/$arch.tsv"
  check "$arch: a net trained for seconds still enters walls" \
    awk -F'\t' 'NR == 2 { exit !($7 > 0) }' "$work/$arch.tsv"
done
# The car's states (x, y, cos psi, sin psi, v): the map check reads the rear axle's position,
# and --state-dims 2 probes the position channels alone.
"$xdtool" gen-data --world car-maze --maze medium --kind stitch --seed 3 --episodes 60 --out "$work/car.xdds" \
  >/dev/null 2>&1 || { echo "FAIL car gen-data"; exit 1; }
for dims in 0 2; do
  "$xdtool" probe-denoiser --data "$work/car.xdds" --maze medium --run "$work/car$dims" --out "$work/car$dims.tsv" \
    --seconds 2 --eval-every 1 --pairs 16 --width 64 --blocks 1 --state-dims $dims >/dev/null
  check "car, --state-dims $dims: exits 0" test $? = 0
  check "car, --state-dims $dims: the data's own segments never enter a wall" \
    awk -F'\t' 'NR > 1 && $10 != 0 { bad = 1 } END { exit !(NR >= 2 && !bad) }' "$work/car$dims.tsv"
done
check "the car's full and position-only nets differ in size" \
  awk -F'\t' 'FNR == 2 { p[FILENAME] = $2 } END { exit !(p[ARGV[1]] > p[ARGV[2]]) }' "$work/car0.tsv" "$work/car2.tsv"
# The loss's channel weights reach the optimiser: the same seed and steps with the heading and
# speed channels weighted 0 train another net (the fixed batch's loss, unweighted, differs).
for cw in 1,1,1,1,1 1,1,0,0,0; do
  "$xdtool" probe-denoiser --data "$work/car.xdds" --maze medium --run "$work/cw$cw" --out "$work/cw$cw.tsv" \
    --seconds 100 --steps 30 --eval-every 100 --pairs 8 --width 32 --blocks 1 --channel-weights $cw >/dev/null
  check "car, --channel-weights $cw: exits 0" test $? = 0
done
check "--channel-weights changes what is trained" \
  awk -F'\t' 'FNR == 2 { l[FILENAME] = $6 } END { exit !(l[ARGV[1]] != "" && l[ARGV[1]] != l[ARGV[2]]) }' \
  "$work/cw1,1,1,1,1.tsv" "$work/cw1,1,0,0,0.tsv"
for bad in 1,1 1,1,1,1,x 0,0,0,0,0 1,1,1,1,-1 1,1,1,1,nan; do
  "$xdtool" probe-denoiser --data "$work/car.xdds" --maze medium --channel-weights "$bad" --run "$work/x" \
    --out "$work/x.tsv" 2>/dev/null
  check "--channel-weights $bad is refused (exit 2)" test $? = 2
done
"$xdtool" probe-denoiser --data "$work/d.xdds" --maze medium --state-dims 3 --run "$work/x" --out "$work/x.tsv" 2>/dev/null
check "--state-dims beyond the data's states is refused (exit 2)" test $? = 2
"$xdtool" probe-denoiser --data "$work/d.xdds" --maze medium --arch rnn --run "$work/x" --out "$work/x.tsv" 2>/dev/null
check "an unknown --arch is refused (exit 2)" test $? = 2
"$xdtool" probe-denoiser --data "$work/d.xdds" --maze medium --arch tcn --kernel 4 --run "$work/x" --out "$work/x.tsv" 2>/dev/null
check "an even --kernel is refused (exit 2)" test $? = 2
"$xdtool" probe-denoiser --data "$work/d.xdds" --maze nowhere --run "$work/x" --out "$work/x.tsv" 2>/dev/null
check "an unknown --maze is refused (exit 2)" test $? = 2
exit $fails
