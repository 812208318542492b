#!/usr/bin/env bash
# xdtool mission, survey and tour given careless or hostile input: each refused with a clear
# message and exit code, before any computation and without writing (or truncating) a file;
# FIFOs and devices refused without blocking; the JSON valid, with null where no value exists.
# usage: inspect_inputs_cli_test.sh XDTOOL PACK INPUTS_DIR (tests/inspect/inputs)
set -uo pipefail
xdtool=$1 pack=$2 inputs=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
# expect CODE MESSAGE DESC -- COMMAND...: exit code CODE within 60 s, MESSAGE in stderr.
expect() {
  local code=$1 message=$2 desc=$3
  shift 4
  timeout 60 "$@" > "$work/out.log" 2> "$work/err.log"
  local rc=$?
  if [ "$rc" -eq "$code" ] && grep -qF -- "$message" "$work/err.log"; then
    echo "PASS: $desc"
  else
    echo "FAIL: $desc (exit $rc, wanted $code with '$message'):"
    cat "$work/err.log"
    fail=1
  fi
}
check() { if "$@"; then echo "PASS: $desc"; else echo "FAIL: $desc"; fail=1; fi; }
no_files() { ! ls "$work"/"$1"* > /dev/null 2>&1; }
no_temporaries() { ! ls "$work" | grep -q '\.tmp-'; }

# A small drone dataset: xdds names its bridge (env drone-bridge-s1).
"$xdtool" gen-data --world drone-bridge --seed 1 --episodes 5 --rows-per-episode 20 --out "$work/drone.xdds" \
  > /dev/null 2>&1 || { echo "FAIL: gen-data"; exit 1; }

# mission: the k-NN options together (each was in range on its own: out-of-bounds accesses).
expect 2 "--knn 21 needs 1 <= K < --vertices 20" "mission --vertices 20 --knn 21 is refused" -- \
  "$xdtool" mission --dataset "$work/drone.xdds" --vertices 20 --knn 21 --pois 4 --seed 1 --budget-ms 50 --out "$work/m"
desc="... and writes nothing"
check no_files m
expect 2 "--knn 4 needs 1 <= K < --vertices 3" "mission --vertices 3 --knn 4 is refused" -- \
  "$xdtool" mission --dataset "$work/drone.xdds" --vertices 3 --knn 4 --pois 1 --seed 1 --budget-ms 50 --out "$work/m"
desc="... and writes nothing"
check no_files m
expect 1 "is more than the dataset's 100 rows" "mission --vertices above the dataset's rows is refused" -- \
  "$xdtool" mission --dataset "$work/drone.xdds" --vertices 200 --knn 5 --pois 4 --seed 1 --out "$work/m"
desc="... and writes nothing"
check no_files m
expect 1 "--bridge-seed 2 is not the bridge of" "mission --bridge-seed 2 on a seed-1 dataset is refused" -- \
  "$xdtool" mission --dataset "$work/drone.xdds" --vertices 20 --knn 5 --pois 4 --seed 1 --bridge-seed 2 --out "$work/m"
desc="... and writes nothing (validated before writing)"
check no_files m
expect 1 "cannot create a temporary file beside it" "mission --out into a missing directory fails before reading the data" -- \
  "$xdtool" mission --dataset "$work/drone.xdds" --vertices 20 --knn 5 --pois 4 --seed 1 --out "$work/missing/m"
desc="mission --vertices 20 --knn 19 (the largest K) writes every file, no temporaries"
check bash -c "'$xdtool' mission --dataset '$work/drone.xdds' --vertices 20 --knn 19 --pois 4 --seed 1 --budget-ms 50 \
  --out '$work/m' > /dev/null 2>&1 && for f in .xdim _vertex _edge _conf _top.svg _side.svg; do test -s '$work/m'\$f || exit 1; done"
desc="... and leaves no temporary file"
check no_temporaries
desc="the written IRIS files hold the 20 vertices"
check test "$(wc -l < "$work/m_vertex")" -eq 20
# Few rows: the POIs on the bridge have no viewpoint here, so tour parses and finds none.
expect 1 "the instance has no POIs" "the written IRIS files read back in tour" -- \
  "$xdtool" tour --iris "$work/m" --root 0 --budget-ms 50 --json "$work/m.json"
expect 1 "--bridge-seed 2 is not the bridge of" "mission --pack --bridge-seed 2 with the seed-1 pack is refused" -- \
  "$xdtool" mission --pack "$pack" --pois 4 --seed 1 --bridge-seed 2 --out "$work/p"
desc="... and writes nothing"
check no_files p

# survey: the POI count list, the pack's requirements, the output first.
expect 2 "an empty list" "survey --pois '' is refused (was SIGSEGV)" -- \
  "$xdtool" survey --pack "$pack" --pois "" --starts 1 --seeds 1 --method graph --json "$work/s.json"
expect 2 "an empty item" "survey --pois 4, is refused" -- \
  "$xdtool" survey --pack "$pack" --pois 4, --starts 1 --seeds 1 --method graph --json "$work/s.json"
expect 2 "4 is listed twice" "survey --pois 4,4 is refused" -- \
  "$xdtool" survey --pack "$pack" --pois 4,4 --starts 1 --seeds 1 --method graph --json "$work/s.json"
expect 2 "' 4' is not a count" "survey --pois ' 4' is refused (decimal digits only)" -- \
  "$xdtool" survey --pack "$pack" --pois " 4" --starts 1 --seeds 1 --method graph --json "$work/s.json"
expect 1 "--bridge-seed 2 is not the bridge of" "survey --bridge-seed 2 with the seed-1 pack is refused" -- \
  "$xdtool" survey --pack "$pack" --pois 4 --bridge-seed 2 --starts 1 --seeds 1 --method graph --json "$work/s.json"
expect 1 "has int8 weights only" "survey --precision float on an int8-only pack is refused" -- \
  "$xdtool" survey --pack "$pack" --pois 4 --precision float --starts 1 --seeds 1 --json "$work/s.json"
# 128 POIs x 6 starts x 100 seeds would fly for hours: the bad path must fail first.
expect 1 "cannot create a temporary file beside it" "survey --json into a missing directory fails before flying" -- \
  "$xdtool" survey --pack "$pack" --pois 128 --starts 6 --seeds 100 --json "$work/missing/s.json"
expect 1 "cannot create a temporary file beside it" "survey --svg into a missing directory fails before flying" -- \
  "$xdtool" survey --pack "$pack" --pois 128 --starts 6 --seeds 100 --json "$work/s.json" --svg "$work/missing/s"
expect 1 "/dev/full: cannot write" "survey --json /dev/full fails" -- \
  "$xdtool" survey --pack "$pack" --pois 4 --starts 1 --seeds 1 --method graph --json /dev/full
desc="no file is left behind by the refused surveys"
check no_files s

# tour: the bounded reader, the POI list, weights near the float maximum, the JSON.
mkfifo "$work/fifo_vertex"
cp "$inputs/ring5_edge" "$work/fifo_edge"
expect 1 "is a FIFO, not a regular file" "tour with a FIFO as PREFIX_vertex is refused without blocking" -- \
  "$xdtool" tour --iris "$work/fifo" --root 0 --budget-ms 50 --json "$work/t.json"
mkfifo "$work/list.fifo"
expect 2 "is a FIFO, not a regular file" "tour --poi-list FIFO is refused without blocking" -- \
  "$xdtool" tour --iris "$inputs/ring5" --root 0 --budget-ms 50 --poi-list "$work/list.fifo" --json "$work/t.json"
expect 2 "is a character device, not a regular file" "tour --poi-list /dev/zero is refused (was gigabytes)" -- \
  "$xdtool" tour --iris "$inputs/ring5" --root 0 --budget-ms 50 --poi-list /dev/zero --json "$work/t.json"
expect 2 "POI 0 is already listed on line 2" "tour --poi-list with a repeated id is refused" -- \
  "$xdtool" tour --iris "$inputs/ring5" --root 0 --budget-ms 50 --poi-list "$inputs/poi_list_repeated_id.txt" \
  --json "$work/t.json"
expect 1 "the edge weights sum to more than 1e+30" "tour on weights near the float maximum is refused" -- \
  "$xdtool" tour --iris "$inputs/float_max_weights" --root 0 --budget-ms 50 --json "$work/t.json"
expect 1 "/dev/full: cannot write" "tour --json /dev/full fails" -- \
  "$xdtool" tour --iris "$inputs/ring5" --root 0 --budget-ms 50 --json /dev/full
echo "previous" > "$work/keep.json"
expect 1 "cannot open" "tour on a missing instance fails" -- \
  "$xdtool" tour --iris "$work/none" --root 0 --budget-ms 50 --json "$work/keep.json"
desc="... and leaves the previous --json as it was"
check bash -c "[ \"\$(cat '$work/keep.json')\" = previous ]"
desc="... with no temporary file"
check no_temporaries
desc="tour --poi-list (ids 2, 0) writes valid JSON: both covered, null for the skipped MILP"
check bash -c "'$xdtool' tour --iris '$inputs/ring5' --root 0 --budget-ms 1000 --milp-timeout-s 0 \
  --poi-list '$inputs/poi_list_ring5.txt' --json '$work/t.json' > /dev/null && python3 - '$work/t.json' <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d['pois'] == 2 and d['groups_unreachable'] == 0 and d['covered_fraction'] == 1.0, d
assert d['onboard_cost'] == 7.0 and d['held_karp_cost'] == 7.0, d
for k in ('milp_cost', 'milp_bound', 'milp_gap', 'milp_optimal', 'milp_s', 'milp_root_lp_s', 'milp_warm_start'):
    assert d[k] is None, k
PY"
desc="tour with the MILP: a proven bound is a number (never CBC's 1e50)"
check bash -c "'$xdtool' tour --iris '$inputs/ring5' --root 0 --budget-ms 1000 --milp-timeout-s 30 \
  --json '$work/t.json' > /dev/null && python3 - '$work/t.json' <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d['milp_optimal'] is True and abs(d['milp_bound'] - d['milp_cost']) < 1e-9 and d['milp_bound'] < 1e40, d
PY"
desc="tour --help says which keys are null"
check bash -c "'$xdtool' tour --help | grep -q 'milp_bound and milp_gap when CBC proved'"
exit $fail
