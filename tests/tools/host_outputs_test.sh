#!/usr/bin/env bash
# The host tools' outputs and inputs as a careless or hostile user meets them: every case below
# ran wrong before (exit 0 after a failed write, invalid JSON, a crash, a silent no-op, minutes
# of work, an unvalidated shell line) and must now exit as documented, with the reason.
# usage: host_outputs_test.sh XDTOOL XDIFFUSERD MEDIUM_PACK DRONE_PACK MISSION_FOR_ANOTHER_GRAPH
set -u
xdtool="$1"; xdiffuserd="$2"; pack="$3"; drone_pack="$4"; other_mission="$5"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fails=0
# expect CODE PATTERN WHAT -- command...: exit code CODE within 60 s, and PATTERN in its output.
expect() {
  local want="$1" pattern="$2" what="$3"; shift 4
  local out got
  out="$(timeout 60 "$@" 2>&1)"; got=$?
  if [ "$got" = "$want" ] && printf '%s' "$out" | grep -q -- "$pattern"; then
    echo "PASS $what (exit $got)"
  else
    echo "FAIL $what: exit $got (want $want), output: $(printf '%s' "$out" | tail -n 3)"
    fails=1
  fi
}
check() {  # check WHAT CONDITION...
  local what="$1"; shift
  if "$@"; then echo "PASS $what"; else echo "FAIL $what"; fails=1; fi
}
valid_json() { python3 -c 'import json, sys; json.load(open(sys.argv[1]))' "$1" 2>/dev/null; }

# ---- failed writes exit 1 with the reason (they exited 0) ----
one_eval=(--tasks --episodes 1 --seeds 1 --quiet)
expect 1 "/dev/full: cannot write" "eval --json /dev/full" -- \
  "$xdtool" eval --pack "$pack" "${one_eval[@]}" --json /dev/full
agents=(eval --agents 2 --tasks --pack "$pack" --episodes 1 --seeds 1 --quiet)
expect 1 "/dev/full: cannot write" "eval --agents 2 --json /dev/full" -- "$xdtool" "${agents[@]}" --json /dev/full
expect 1 "cannot create a temporary file beside it" "eval --agents 2 --svg into a directory that cannot exist" -- \
  "$xdtool" "${agents[@]}" --svg /proc/xd-no-such-dir
expect 1 "/dev/full: cannot write" "gen-data --out /dev/full" -- \
  "$xdtool" gen-data --maze medium --kind stitch --seed 1 --episodes 2 --rows-per-episode 10 --out /dev/full
expect 1 "cannot create a temporary file beside it" "gen-data --out into a missing directory" -- \
  "$xdtool" gen-data --maze medium --kind stitch --seed 1 --episodes 2 --rows-per-episode 10 --out "$work/no/d.xdds"
expect 1 "/dev/full: cannot write" "inspect --graph-json /dev/full" -- "$xdtool" inspect "$pack" --graph-json /dev/full

# ---- atomic: a good file stays when the next write of it fails; no temporary is left ----
"$xdtool" eval --pack "$pack" "${one_eval[@]}" --json "$work/e.json" >/dev/null 2>&1
cp "$work/e.json" "$work/e.before"
mkdir "$work/ro" && cp "$work/e.json" "$work/ro/e.json"
if [ "$(id -u)" != 0 ]; then
  chmod 555 "$work/ro"
  expect 1 "cannot create a temporary file beside it" "eval --json into a read-only directory" -- \
    "$xdtool" eval --pack "$pack" "${one_eval[@]}" --json "$work/ro/e.json"
  chmod 755 "$work/ro"
  check "the previous eval JSON is untouched" cmp -s "$work/ro/e.json" "$work/e.before"
fi
check "no temporary file left beside eval's JSON" test "$(ls -A "$work" | grep -c '\.tmp-')" = 0

# ---- every JSON written is valid JSON, the same keys as before ----
cp "$pack" "$work/quote\"and\\back.xdp"
"$xdtool" eval --pack "$work/quote\"and\\back.xdp" "${one_eval[@]}" --json "$work/q.json" >/dev/null 2>&1
check "eval's JSON is valid with a quote and a backslash in the pack path" valid_json "$work/q.json"
check "eval's JSON names that pack path exactly" \
  python3 -c 'import json, sys; assert json.load(open(sys.argv[1]))["pack"] == sys.argv[2]' "$work/q.json" \
  "$work/quote\"and\\back.xdp"
check "eval's JSON keeps its keys" python3 - "$work/q.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
want = ["pack", "env", "method", "precision", "seeds", "episodes", "success_rate", "success_rate_mean_over_seeds",
        "success_rate_std_over_seeds", "steps_to_goal_mean", "optimal_steps_mean", "steps_over_optimal_mean",
        "mean_squared_jerk", "latency_ms", "plan_calls", "replans", "resyncs", "route_blocks_added", "deadline_ms",
        "deadline_misses", "heap_allocations_after_configure", "arena_bytes", "arena_high_water_bytes",
        "first_outcomes", "episodes_detail", "per_task"]
assert list(j) == want, list(j)
assert list(j["episodes_detail"][0]) == ["seed", "task", "start", "goal", "success", "steps", "replans",
                                         "first_outcome", "first_reason", "plan_hash"]
assert len(j["episodes_detail"]) == 5 and sorted(j["per_task"]) == ["1", "2", "3", "4", "5"]
PY
"$xdtool" "${agents[@]}" --json "$work/a.json" >/dev/null 2>&1
check "eval --agents writes valid JSON" valid_json "$work/a.json"
"$xdtool" inspect "$pack" --graph-json "$work/g.json" >/dev/null 2>&1
check "inspect --graph-json writes valid JSON" valid_json "$work/g.json"
"$xdtool" demo --maze medium --seed 3 --out-dir "$work/demo" >/dev/null 2>&1
check "demo's problem file is valid JSON" bash -c "ls '$work'/demo/*.json >/dev/null && for f in '$work'/demo/*.json; do python3 -c 'import json,sys; json.load(open(sys.argv[1]))' \"\$f\" || exit 1; done"

# ---- inputs that were silently ignored or crashed ----
"$xdtool" gen-data --maze medium --kind stitch --seed 1 --episodes 3 --rows-per-episode 20 --out "$work/d.npz" \
  >/dev/null 2>&1
expect 1 "is an npz dataset, not a planner pack" "inspect FILE.npz --graph-json (was ignored, exit 0)" -- \
  "$xdtool" inspect "$work/d.npz" --graph-json "$work/never.json"
check "inspect FILE.npz --graph-json wrote nothing" test ! -e "$work/never.json"
if "$xdtool" --help 2>&1 | grep -q probe-denoiser; then
  "$xdtool" gen-data --maze medium --kind stitch --seed 1 --episodes 4 --rows-per-episode 156 --out "$work/d156.xdds" \
    >/dev/null 2>&1
  expect 1 "no episode of the dataset is longer than 156 rows" "probe-denoiser on 156-row episodes (was SIGFPE)" -- \
    "$xdtool" probe-denoiser --data "$work/d156.xdds" --maze medium --run "$work/p" --out "$work/p.tsv" --seconds 1
  "$xdtool" gen-data --maze medium --kind stitch --seed 1 --episodes 4 --rows-per-episode 200 --out "$work/d200.xdds" \
    >/dev/null 2>&1
  expect 1 "/dev/full: cannot write" "probe-denoiser --out /dev/full (exited 0)" -- \
    "$xdtool" probe-denoiser --data "$work/d200.xdds" --maze medium --run "$work/p" --out /dev/full --seconds 1 \
    --width 16 --blocks 1 --pairs 4
  expect 1 "wrong magic" "unpack refuses a bad pack" -- \
    "$xdtool" unpack --pack "$work/d.npz" --run "$work/unpacked"
  check "unpack created no --run directory for a refused pack" test ! -e "$work/unpacked"
fi

# ---- CAN operator tools ----
expect 2 "is not an interface name" "can encode --interface with shell syntax" -- \
  "$xdtool" can encode --command abort --mission 7 --interface 'can0;rm -rf x'
expect 2 "is not an interface name" "can encode --send with a space" -- \
  "$xdtool" can encode --command abort --mission 7 --send 'can 0'
expect 2 "is not an interface name" "can encode --interface of 16 characters" -- \
  "$xdtool" can encode --command abort --mission 7 --interface abcdefghijklmnop
frame="$("$xdtool" can encode --command abort --mission 7)"
frame="${frame#cansend can0 }"
awk -v f="$frame" 'BEGIN { for (i = 0; i < 200000; i++) printf "(%d.000000) if%d %s\n", 10 + i, i, f }' > "$work/many.log"
expect 0 "malformed_lines=0" "can decode of 200000 interface names (was quadratic: minutes)" -- \
  "$xdtool" can decode "$work/many.log"

# ---- the daemon: errors in the order an operator can fix them ----
expect 2 "is for another graph than" "xdiffuserd --mission for another graph: refused before the CAN link opens" -- \
  "$xdiffuserd" --pack "$drone_pack" --mission "$other_mission" --can xd-none0 --run-for-s 1
out="$(timeout 20 "$xdiffuserd" --pack "$pack" --can abcdefghijklmnopq --run-for-s 1 2>&1)"
check "xdiffuserd --can with a 17-character name says why, not errno 0" \
  bash -c "printf '%s' '$out' | grep -q 'not a valid interface name (1 to 15 characters)' && ! printf '%s' '$out' | grep -q 'errno 0'"
exit $fails
