#!/usr/bin/env bash
# `xdtool make-pack` end to end on a tiny map with a tiny budget (docs/maps.md): the plumbing,
# not the quality (a few dozen training steps plan badly, so no success rate is checked). The
# pack loads, is the map's env and plans closed loop with zero heap; a finished run resumes to
# the same bytes; a run killed part-way resumes and completes; a run whose last stages are
# undone retrains them from the checkpoints to the same pack; the refusals (car, a budget too
# small, a bad map, an unwritable --out, a run directory of other options) exit 1 or 2 and
# write nothing. usage: make_pack_test.sh XDTOOL
set -u
xdtool="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fails=0
# expect CODE PATTERN WHAT -- command...: exit code CODE within 300 s, and PATTERN in its output.
expect() {
  local want="$1" pattern="$2" what="$3"; shift 4
  local out got
  out="$(timeout 300 "$@" 2>&1)"; got=$?
  printf '%s\n' "$out" > "$work/last.log"
  if [ "$got" = "$want" ] && printf '%s' "$out" | grep -q -- "$pattern"; then
    echo "PASS $what (exit $got)"
  else
    echo "FAIL $what: exit $got (want $want), output: $(printf '%s' "$out" | tail -n 5)"
    fails=1
  fi
}

# An S-shaped corridor of 4 m cells, 7 x 5 cells (28 x 20 m): along the top row, down at the
# right, back along the bottom row.
cat > "$work/tiny.map" <<'MAP'
type octile
height 5
width 7
map
@@@@@@@
@.....@
@@@@@.@
@.....@
@@@@@@@
MAP
tiny=(--map "$work/tiny.map" --map-cell-m 4 --stitch-episodes 30 --explore-episodes 3 --graph-n 100
      --graph-k 10 --check-problems 3 --probe-steps 5 --max-tdr-steps 40 --max-denoiser-steps 40 --quiet)

expect 0 "wrote $work/tiny.xdp" "make-pack on a tiny map" -- \
  "$xdtool" make-pack "${tiny[@]}" --minutes 3 --out "$work/tiny.xdp" --run "$work/run"
grep -q "check: xdiffuser: success" "$work/last.log" || { echo "FAIL make-pack: no closed-loop check line"; fails=1; }
grep -q "plan: TDR 40 steps (25 at gamma 0.99" "$work/last.log" || { echo "FAIL make-pack: not the capped plan"; fails=1; }
expect 0 "pointmap-tiny" "the pack opens and is the map's env" -- "$xdtool" inspect "$work/tiny.xdp"
expect 0 "success" "eval --map plans on the pack" -- "$xdtool" eval --map "$work/tiny.map" --map-cell-m 4 \
  --pack "$work/tiny.xdp" --problems "$work/run/problems.json" --seeds 1 --quiet --json "$work/e.json"
grep -q '"heap_allocations_after_configure": 0,' "$work/e.json" || { echo "FAIL eval: heap in plan()"; fails=1; }

# A finished run: the same command writes the same pack again.
expect 0 "is complete" "a finished run resumes" -- \
  "$xdtool" make-pack "${tiny[@]}" --minutes 3 --out "$work/again.xdp" --run "$work/run"
cmp -s "$work/tiny.xdp" "$work/again.xdp" || { echo "FAIL resume: a finished run wrote another pack"; fails=1; }

# Undo the last stages (the state says: graph done): the denoiser continues from its
# checkpoint (already at its last step), and the export gives the same bytes.
sed -i 's/^stage .*/stage 5/' "$work/run/make-pack.state"
rm -f "$work/run/denoiser.xdfn" "$work/run/pack.xdp"
expect 0 "resuming after stage graph" "a run resumes after the graph" -- \
  "$xdtool" make-pack "${tiny[@]}" --minutes 3 --out "$work/resumed.xdp" --run "$work/run"
cmp -s "$work/tiny.xdp" "$work/resumed.xdp" || { echo "FAIL resume: retrained stages gave another pack"; fails=1; }

# Killed part-way (once the data is written), then run again: it resumes and completes.
"$xdtool" make-pack "${tiny[@]}" --minutes 3 --out "$work/killed.xdp" --run "$work/run2" > "$work/killed.log" 2>&1 &
pid=$!
for _ in $(seq 600); do
  grep -q '^stage [1-9]' "$work/run2/make-pack.state" 2>/dev/null && break
  sleep 0.1
done
kill -9 "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
[ -e "$work/killed.xdp" ] && { echo "FAIL kill: --out was written before the end"; fails=1; }
expect 0 "resuming after stage" "a killed run resumes" -- \
  "$xdtool" make-pack "${tiny[@]}" --minutes 3 --out "$work/killed.xdp" --run "$work/run2"
[ -s "$work/killed.xdp" ] || { echo "FAIL kill: the resumed run wrote no pack"; fails=1; }
# With the same step plan (the caps bind unless the machine is very slow), the killed and
# resumed run made the same pack as the one never interrupted.
plan() { grep -E '^(tdr_early_steps|tdr_steps|denoiser_steps) ' "$1/make-pack.state"; }
if [ "$(plan "$work/run")" = "$(plan "$work/run2")" ]; then
  cmp -s "$work/tiny.xdp" "$work/killed.xdp" || { echo "FAIL kill: the resumed run made another pack"; fails=1; }
else
  echo "NOTE kill: another step plan than the first run's (a slow machine): packs not compared"
fi

# Refusals: nothing written.
expect 2 "not available on a user's map" "--vehicle car is refused" -- \
  "$xdtool" make-pack "${tiny[@]}" --vehicle car --out "$work/car.xdp" --run "$work/run-car"
expect 2 "cannot hold the recipe" "a budget too small is refused" -- \
  "$xdtool" make-pack "${tiny[@]}" --minutes 0.2 --out "$work/small.xdp" --run "$work/run-small"
printf 'type octile\nheight 2\nwidth 2\nmap\n@@\n' > "$work/bad.map"
expect 1 "bad.map" "a bad map is refused" -- \
  "$xdtool" make-pack --map "$work/bad.map" --out "$work/bad.xdp" --run "$work/run-bad"
expect 1 "does not exist" "an --out in a missing directory is refused" -- \
  "$xdtool" make-pack "${tiny[@]}" --out "$work/no/such/dir/p.xdp" --run "$work/run-out"
expect 1 "holds a make-pack run of another map or other options" "a run directory of other options" -- \
  "$xdtool" make-pack "${tiny[@]}" --seed 9 --out "$work/other.xdp" --run "$work/run"
for f in car.xdp small.xdp bad.xdp other.xdp run-car run-small run-bad run-out; do
  [ -e "$work/$f" ] && { echo "FAIL refusal: $f was written"; fails=1; }
done
expect 2 "" "an unknown vehicle is a usage error" -- \
  "$xdtool" make-pack "${tiny[@]}" --vehicle boat --out "$work/boat.xdp"
exit $fails
