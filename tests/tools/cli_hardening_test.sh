#!/usr/bin/env bash
# The host programs on hostile input (issue 13, "Why"): each case ran wrong before the fix
# (abort, hang, silent overflow, exit 0 with no reason) and must now exit as documented, with
# the reason on stderr. usage: cli_hardening_test.sh XDTOOL XDIFFUSERD PACK
set -u
xdtool="$1"; xdiffuserd="$2"; pack="$3"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fails=0
# expect CODE PATTERN WHAT -- command...: exit code CODE within 20 s, and PATTERN in its output.
expect() {
  local want="$1" pattern="$2" what="$3"; shift 4
  local out got
  out="$(timeout 20 "$@" 2>&1)"; got=$?
  if [ "$got" = "$want" ] && printf '%s' "$out" | grep -q -- "$pattern"; then
    echo "PASS $what (exit $got)"
  else
    echo "FAIL $what: exit $got (want $want), output: $(printf '%s' "$out" | tail -n 3)"
    fails=1
  fi
}

expect 1 "is a directory" "inspect a directory" -- "$xdtool" inspect /tmp
expect 1 "is a character device" "inspect /dev/zero (no hang)" -- "$xdtool" inspect /dev/zero
truncate -s 200M "$work/big.json"
expect 1 "over the limit of 16777216 bytes" "a 200 MB problem file is refused unread" -- \
  "$xdtool" eval --pack "$pack" --problems "$work/big.json"
expect 2 "0..18446744073709551615" "gen-data --seed 2^64" -- \
  "$xdtool" gen-data --maze medium --kind stitch --seed 18446744073709551616 --out "$work/d.xdds"
expect 2 "not in range 1 to 100000" "eval --episodes 2^64" -- \
  "$xdtool" eval --pack "$pack" --tasks --episodes 18446744073709551616
expect 2 "not finite" "eval --guidance nan" -- "$xdtool" eval --pack "$pack" --tasks --guidance nan
expect 2 "not in range 0.000000 to 1.000000" "eval --guidance 2" -- "$xdtool" eval --pack "$pack" --tasks --guidance 2
expect 2 "not in range 1 to 40" "eval --candidates 0" -- "$xdtool" eval --pack "$pack" --tasks --candidates 0
cat > "$work/wall.json" <<'JSON'
{"maze": "giant", "problems": [{"start": [0, 0], "goal": [52, 36], "task": 1},
                               {"start": [0, 0], "goal": [2, 2], "task": 3}]}
JSON
expect 1 "problem 1 (task 3): goal (2.00, 2.00) is in a wall" "eval: a goal in a wall" -- \
  "$xdtool" eval --pack "$pack" --problems "$work/wall.json"
expect 1 "cannot create" "eval: every --svg write fails" -- \
  "$xdtool" eval --pack "$pack" --tasks --episodes 1 --seeds 1 --quiet --svg /proc/xd-no-such-dir
"$xdtool" gen-data --maze medium --kind stitch --seed 1 --episodes 3 --rows-per-episode 20 --out "$work/d.npz" \
  >/dev/null 2>&1
expect 0 "npz dataset, .* 60 rows" "inspect recognises an npz dataset" -- "$xdtool" inspect "$work/d.npz"
expect 2 "not in range 1 to 40" "xdiffuserd --candidates 64 (planner cap 40)" -- \
  "$xdiffuserd" --pack "$pack" --candidates 64
"$xdtool" eval --pack "$pack" --tasks --episodes 1 --seeds 1 --quiet --json "$work/e.json" >/dev/null 2>&1
if grep -q '"episodes_detail"' "$work/e.json" && grep -q '"first_outcomes": {"exact": 5}' "$work/e.json" &&
   grep -q '"plan_hash": "[0-9a-f]\{16\}"' "$work/e.json"; then
  echo "PASS eval JSON has per-outcome counts and episodes_detail"
else
  echo "FAIL eval JSON lacks per-outcome counts or episodes_detail"; fails=1
fi
exit $fails
