#!/usr/bin/env bash
# The host programs on hostile input: each case ran wrong before the fix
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
expect 2 "not in range 0 to 18446744073709551615" "gen-data --seed 2^64" -- \
  "$xdtool" gen-data --maze medium --kind stitch --seed 18446744073709551616 --out "$work/d.xdds"
expect 2 "not in range 1 to 100000" "eval --episodes 2^64" -- \
  "$xdtool" eval --pack "$pack" --tasks --episodes 18446744073709551616
expect 2 "not finite" "eval --guidance nan" -- "$xdtool" eval --pack "$pack" --tasks --guidance nan
expect 2 "not in range 0 to 1" "eval --guidance 2" -- "$xdtool" eval --pack "$pack" --tasks --guidance 2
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
# Every other command line is CLI11 too (host/include/xd/host/cli.h): overflow, out of range and NaN are
# refused with the range, before any work. CLI11's own integer reading would take 2^64 as 2^64-1,
# -1 as 2^64-1 and 010 as octal 8; cli::integer refuses the first two and reads 010 as ten.
u64max=18446744073709551615
expect 2 "not in range 0 to $u64max" "gen-data --world drone-bridge --bridge-seed 2^64" -- \
  "$xdtool" gen-data --world drone-bridge --bridge-seed 18446744073709551616 --seed 1 --out "$work/x.xdds"
expect 2 "not in range 0 to $u64max" "gen-data --seed -1 (no wrap-around)" -- \
  "$xdtool" gen-data --maze medium --kind stitch --seed -1 --out "$work/x.xdds"
expect 2 "is not finite" "gen-data --noise nan" -- \
  "$xdtool" gen-data --maze medium --kind stitch --seed 1 --noise nan --out "$work/x.xdds"
expect 2 "not in range 1 to 10000000" "gen-data --episodes 0" -- \
  "$xdtool" gen-data --maze medium --kind stitch --seed 1 --episodes 0 --out "$work/x.xdds"
expect 2 "is not finite" "gen-data --world drone-bridge --plan-margin inf" -- \
  "$xdtool" gen-data --world drone-bridge --seed 1 --plan-margin inf --out "$work/x.xdds"
for seed in 010 10; do
  "$xdtool" gen-data --maze medium --kind stitch --seed "$seed" --episodes 2 --rows-per-episode 10 \
    --out "$work/seed-$seed.xdds" >/dev/null 2>&1
done
if cmp -s "$work/seed-010.xdds" "$work/seed-10.xdds"; then
  echo "PASS gen-data --seed 010 is decimal ten (not octal)"
else
  echo "FAIL gen-data --seed 010 and --seed 10 differ"; fails=1
fi
expect 2 "not in range 0 to $u64max" "plot --episodes 2^64" -- \
  "$xdtool" plot --maze medium --out "$work/p.svg" --episodes 18446744073709551616
expect 2 "not in range 0 to $u64max" "demo --seed 2^64" -- "$xdtool" demo --seed 18446744073709551616
expect 2 "FILE is required" "inspect without a file" -- "$xdtool" inspect
expect 2 "not in range 1 to 100000" "bench --pack --repeats 2^64" -- \
  "$xdtool" bench --pack "$pack" --repeats 18446744073709551616
expect 2 "not in range 1 to 3600000" "tour --budget-ms 0" -- \
  "$xdtool" tour --iris "$work/none" --root 0 --budget-ms 0 --json "$work/t.json"
expect 2 "is not finite" "tour --hk-max-work nan" -- \
  "$xdtool" tour --iris "$work/none" --root 0 --budget-ms 5 --hk-max-work nan --json "$work/t.json"
expect 2 "not in range 1 to 128" "mission --pois 129" -- \
  "$xdtool" mission --dataset "$work/none" --pois 129 --seed 1 --out "$work/m"
expect 2 "not in range 2 to 200000" "mission --vertices 2^64 + 1" -- \
  "$xdtool" mission --dataset "$work/none" --pois 8 --seed 1 --vertices 18446744073709551617 --out "$work/m"
expect 2 "not in range 1 to 100000" "eval --agents --episodes 2^64" -- \
  "$xdtool" eval --pack "$pack" --tasks --agents 2 --episodes 18446744073709551616
expect 2 "is not finite" "eval --agents --guidance nan" -- "$xdtool" eval --pack "$pack" --tasks --agents 2 --guidance nan
expect 2 "not in range 0.01 to 100" "eval --agents --quantum-tdr 0" -- \
  "$xdtool" eval --pack "$pack" --tasks --agents 2 --quantum-tdr 0
expect 2 "not in range 1 to 1000" "eval --seeds -1 (no wrap-around)" -- "$xdtool" eval --pack "$pack" --tasks --seeds -1
if "$xdtool" --help | grep -q train-tdr; then  # the learning commands need LibTorch
  expect 2 "not in range 1 to 100000000" "train-tdr --steps 2^64" -- \
    "$xdtool" train-tdr --data synthetic:corridor --run "$work/r" --steps 18446744073709551616
  expect 2 "is not finite" "train-tdr --gamma nan" -- \
    "$xdtool" train-tdr --data synthetic:corridor --run "$work/r" --gamma nan
  expect 2 "is not finite" "build-graph --alpha inf" -- \
    "$xdtool" build-graph --data synthetic:corridor --run "$work/r" --alpha inf
  expect 2 "not in range 1e-09 to 1" "train-denoiser --lr 2" -- \
    "$xdtool" train-denoiser --data synthetic:corridor --run "$work/r" --lr 2
  expect 2 "not in range 50 to 100" "export --activation-percentile 101" -- \
    "$xdtool" export --data synthetic:corridor --run "$work/r" --out "$work/p.xdp" --activation-percentile 101
  expect 2 "The following argument was not expected" "export: a stray argument" -- \
    "$xdtool" export --data synthetic:corridor --run "$work/r" --out "$work/p.xdp" stray
else
  echo "SKIP train-tdr, build-graph, train-denoiser, export (xdtool built without LibTorch)"
fi
for command in gen-data plot demo inspect tour mission "eval --agents 2" train-tdr; do
  if ! "$xdtool" --help | grep -q "^  ${command%% *} "; then continue; fi
  # shellcheck disable=SC2086  # the command may carry an option
  expect 0 "Usage:" "$command --help" -- "$xdtool" $command --help
done
"$xdtool" eval --pack "$pack" --tasks --episodes 1 --seeds 1 --quiet --json "$work/e.json" >/dev/null 2>&1
if python3 - "$work/e.json" <<'PY'
import json, re, sys
j = json.load(open(sys.argv[1]))
assert j["first_outcomes"] == {"exact": 5} and len(j["episodes_detail"]) == 5
assert all(re.fullmatch("[0-9a-f]{16}", e["plan_hash"]) for e in j["episodes_detail"])
PY
then
  echo "PASS eval JSON has per-outcome counts and episodes_detail"
else
  echo "FAIL eval JSON lacks per-outcome counts or episodes_detail"; fails=1
fi
exit $fails
