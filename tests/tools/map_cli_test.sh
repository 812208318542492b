#!/usr/bin/env bash
# A user's map on the command line (docs/maps.md): `xdtool map` reads the shipped test maze in
# both formats, writes random problems and a picture; `xdtool eval --map` runs a pack on it and
# writes the maze evaluation's JSON keys; every bad map under tests/maps/bad exits 1 with its
# reason. usage: map_cli_test.sh XDTOOL MAP_DIR PACK
set -u
xdtool="$1"; maps="$2"; pack="$3"
bad="$maps/bad"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fails=0
# expect CODE PATTERN WHAT -- command...: exit code CODE within 120 s, and PATTERN in its output.
expect() {
  local want="$1" pattern="$2" what="$3"; shift 4
  local out got
  out="$(timeout 120 "$@" 2>&1)"; got=$?
  if [ "$got" = "$want" ] && printf '%s' "$out" | grep -q -- "$pattern"; then
    echo "PASS $what (exit $got)"
  else
    echo "FAIL $what: exit $got (want $want), output: $(printf '%s' "$out" | tail -n 3)"
    fails=1
  fi
}

expect 0 "96 x 72 cells of 0.5 m" "map: the test maze as YAML + PGM" -- \
  "$xdtool" map --map "$maps/grid-maze-9x12.yaml" --problems-out "$work/p.json" --count 20 --seed 3 --svg "$work/m.svg"
expect 0 "96 x 72 cells of 0.5 m" "map: the test maze as YAML + PNG" -- "$xdtool" map --map "$maps/grid-maze-9x12-png.yaml"
expect 0 "12 x 9 cells of 4 m" "map: the test maze as MovingAI" -- \
  "$xdtool" map --map "$maps/grid-maze-9x12.map" --map-cell-m 4 --problems "$work/p.json"
if grep -q '"maze"' "$work/p.json" || [ "$(grep -c '"start"' "$work/p.json")" != 20 ]; then
  echo "FAIL map: the problem file is not 20 problems in the map's frame"; fails=1
fi
grep -q "<rect" "$work/m.svg" || { echo "FAIL map: no walls in the picture"; fails=1; }
"$xdtool" map --map "$maps/grid-maze-9x12.yaml" --problems-out "$work/p2.json" --count 20 --seed 3 >/dev/null
cmp -s "$work/p.json" "$work/p2.json" || { echo "FAIL map: the same seed gave other problems"; fails=1; }

# eval --map: the large pack on the new maze (it was never trained there, so success is not the
# point here: the keys are, and zero heap). Five problems keep it short.
"$xdtool" map --map "$maps/grid-maze-9x12.yaml" --problems-out "$work/p5.json" --count 5 --seed 3 >/dev/null
expect 0 "map              .*grid-maze-9x12.yaml" "eval --map runs a pack on the map" -- \
  "$xdtool" eval --map "$maps/grid-maze-9x12.yaml" --pack "$pack" --problems "$work/p5.json" --seeds 1 --quiet \
  --json "$work/e.json" --svg "$work/pictures"
for key in success_rate steps_over_optimal_mean optimal_steps_mean heap_allocations_after_configure latency_ms \
           episodes_detail; do
  grep -q "\"$key\"" "$work/e.json" || { echo "FAIL eval --map: no \"$key\" in the JSON"; fails=1; }
done
grep -q '"heap_allocations_after_configure": 0,' "$work/e.json" || { echo "FAIL eval --map: heap in plan()"; fails=1; }
echo '{"maze": "large", "problems": [{"start": [0, 0], "goal": [8, 8]}]}' > "$work/maze.json"
expect 1 "is for the large maze, not in the frame of the map" "eval --map refuses a maze's problem file" -- \
  "$xdtool" eval --map "$maps/grid-maze-9x12.yaml" --pack "$pack" --problems "$work/maze.json"
expect 1 "names no maze" "eval without --map refuses a map's problem file" -- \
  "$xdtool" eval --pack "$pack" --problems "$work/p.json"
echo '{"problems": [{"start": [2, 2], "goal": [6, 6]}]}' > "$work/wall.json"
expect 1 "is in a wall" "eval --map: a start in a wall" -- \
  "$xdtool" eval --map "$maps/grid-maze-9x12.yaml" --pack "$pack" --problems "$work/wall.json"
expect 2 "OGBench maze tasks" "eval --map --tasks" -- \
  "$xdtool" eval --map "$maps/grid-maze-9x12.yaml" --pack "$pack" --tasks

# gen-data --map: a small stitch dataset on the test maze, the same bytes for the same seed.
expect 0 "3 episodes, 60 rows" "gen-data --map stitch" -- "$xdtool" gen-data --map "$maps/grid-maze-9x12.yaml" \
  --kind stitch --seed 4 --episodes 3 --rows-per-episode 20 --out "$work/d1.xdds"
"$xdtool" gen-data --map "$maps/grid-maze-9x12.yaml" --kind stitch --seed 4 --episodes 3 --rows-per-episode 20 \
  --out "$work/d2.xdds" >/dev/null 2>&1
cmp -s "$work/d1.xdds" "$work/d2.xdds" || { echo "FAIL gen-data --map: the same seed gave other bytes"; fails=1; }
expect 0 "2 episodes, 40 rows" "gen-data --map explore (MovingAI)" -- "$xdtool" gen-data \
  --map "$maps/grid-maze-9x12.map" --map-cell-m 4 --kind explore --seed 4 --episodes 2 --rows-per-episode 20 \
  --out "$work/e.npz"
expect 1 "no free space" "gen-data --map on a bad map" -- "$xdtool" gen-data --map "$bad/no-free-space.yaml" \
  --kind stitch --seed 1 --out "$work/x.xdds"

# Bad maps: exit 1 and the reason.
expect 1 "does-not-exist.pgm: cannot open" "missing image" -- "$xdtool" map --map "$bad/missing-image.yaml"
expect 1 "6912 pixel bytes but 6000 follow" "PGM shorter than its header" -- "$xdtool" map --map "$bad/short-pgm.yaml"
expect 1 "wrong width or height" "PGM longer than its header" -- "$xdtool" map --map "$bad/long-pgm.yaml"
expect 1 "over the limit of 4194304 cells" "3000 x 3000 pixels" -- "$xdtool" map --map "$bad/huge.yaml"
expect 1 "too large for the evaluator" "96 x 72 cells of 50 m" -- "$xdtool" map --map "$bad/too-large-extent.yaml"
expect 1 "no free space" "an all-black map" -- "$xdtool" map --map "$bad/no-free-space.yaml"
expect 1 "0 <= free_thresh < occupied_thresh <= 1" "free above occupied" -- \
  "$xdtool" map --map "$bad/thresholds-swapped.yaml"
expect 1 "occupied_thresh 1.2" "occupied above 1" -- "$xdtool" map --map "$bad/threshold-above-one.yaml"
expect 1 "resolution: expected a finite number > 0" "resolution 0" -- "$xdtool" map --map "$bad/resolution-zero.yaml"
expect 1 "resolution: expected a finite number > 0" "resolution NaN" -- "$xdtool" map --map "$bad/resolution-nan.yaml"
expect 1 "yaw of 0.785" "a rotated origin" -- "$xdtool" map --map "$bad/yaw.yaml"
expect 1 "not valid YAML\|origin" "a truncated YAML" -- "$xdtool" map --map "$bad/truncated.yaml"
expect 1 "16-bit grey images are not supported" "a 16-bit PNG" -- "$xdtool" map --map "$bad/grey16-png.yaml"
expect 1 "palette images are not supported" "a palette PNG" -- "$xdtool" map --map "$bad/palette-png.yaml"
expect 1 "PNG: " "a truncated PNG" -- "$xdtool" map --map "$bad/truncated-png.yaml"
expect 1 "rows but the header says height 10" "MovingAI height above its rows" -- \
  "$xdtool" map --map "$bad/height-mismatch.map"
expect 1 "characters but the header says width 12" "MovingAI row shorter than width" -- \
  "$xdtool" map --map "$bad/width-mismatch.map"
expect 1 "unknown terrain" "MovingAI unknown character" -- "$xdtool" map --map "$bad/unknown-terrain.map"
expect 1 "the map has 3 rows" "a truncated MovingAI file" -- "$xdtool" map --map "$bad/truncated.map"
expect 1 "not a map file" "an unknown extension" -- "$xdtool" map --map "$maps/grid-maze-9x12.pgm"
mkdir "$work/dir.yaml"
expect 1 "is a directory" "a directory named like a map" -- "$xdtool" map --map "$work/dir.yaml"
exit $fails
