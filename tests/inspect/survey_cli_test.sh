#!/usr/bin/env bash
# xdtool survey end to end on the shipped drone pack: both methods on one short mission, the
# documented JSON keys present and consistent, the pictures written, bad flags refused.
# usage: survey_cli_test.sh XDTOOL PACK
set -uo pipefail
xdtool=$1 pack=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail=0
check() { if "$@"; then echo "PASS: $desc"; else echo "FAIL: $desc"; fail=1; fi; }

for method in xdiffuser graph; do
  desc="survey --method $method runs and writes its JSON and pictures"
  survey() { "$xdtool" survey --pack "$pack" --pois 4,8 --starts 1 --seeds 1 --method "$method" --rounds 50 \
    --budget-ms 60000 --json "$out/$method.json" --svg "$out/$method" > "$out/$method.log" 2>&1; }
  check survey
  desc="survey --method $method: the documented keys, coverage in [0, 1], zero heap, per-n entries"
  check python3 - "$out/$method.json" <<'PY'
import json, math, sys
d = json.load(open(sys.argv[1]))
assert 0.0 <= d["coverage_mean"] <= 1.0
assert d["contact_s_max"] >= 0.0
assert d["heap_allocations_after_configure"] == 0
assert sorted(d["per_n"]) == ["4", "8"]
for n, v in d["per_n"].items():
    for key in ("coverage_mean", "contact_s_max", "tour_ms_p99", "plan_ms_p99", "tour_cost", "milp_cost", "milp_gap"):
        assert key in v, key
    assert v["tour_cost"] > 0
runs = d["runs"]
assert len(runs) == 2
assert abs(d["coverage_mean"] - sum(r["coverage"] for r in runs) / 2) < 1e-9
if d["method"] == "graph":
    assert all(r["windows"] == 0 for r in runs)
    # No plan calls: null, not a 0 ms percentile.
    assert all(r["plan_ms_p99"] is None for r in runs)
    assert all(v["plan_ms_p99"] is None for v in d["per_n"].values())
else:
    assert all(r["windows"] > 0 for r in runs)
    assert all(r["plan_ms_p99"] > 0 for r in runs)
assert all(r["full_coverage_s"] is None or r["full_coverage_s"] > 0 for r in runs)
PY
  desc="survey --method $method: pictures"
  check test -s "$out/${method}_n4_top.svg" -a -s "$out/${method}_n8_side.svg" -a -s "$out/${method}_coverage.svg"
done

desc="survey refuses --pois 0"
check bash -c "! '$xdtool' survey --pack '$pack' --pois 0 --json '$out/x.json' 2>/dev/null"
desc="survey refuses --pois 129"
check bash -c "! '$xdtool' survey --pack '$pack' --pois 4,129 --json '$out/x.json' 2>/dev/null"
desc="survey refuses --guidance nan"
check bash -c "! '$xdtool' survey --pack '$pack' --guidance nan --json '$out/x.json' 2>/dev/null"
desc="survey refuses a maze pack with a reason"
check bash -c "'$xdtool' survey --pack '$(dirname "$pack")/../pointmaze-medium-stitch.xdp' --pois 4 --json '$out/x.json' 2>&1 | grep -q drone"

# xdtool mission --pack: the mission file xdiffuserd --mission flies, on the pack's own graph.
desc="mission --pack writes a mission file that reads back on the pack graph"
check bash -c "'$xdtool' mission --pack '$pack' --pois 8 --seed 5 --out '$out/m8' | grep -q '8 POIs (0 with no viewpoint).*3000 vertices' && test -s '$out/m8.xdim'"
desc="mission --pack is deterministic (same POIs, groups and fingerprint)"
check bash -c "'$xdtool' mission --pack '$pack' --pois 8 --seed 5 --out '$out/m8b' >/dev/null && cmp -s '$out/m8.xdim' '$out/m8b.xdim'"
desc="mission refuses --pack with --dataset"
check bash -c "! '$xdtool' mission --pack '$pack' --dataset '$out/none' --pois 8 --seed 5 --out '$out/m' 2>/dev/null"
desc="mission needs --pack or --dataset"
check bash -c "'$xdtool' mission --pois 8 --seed 5 --out '$out/m' 2>&1 | grep -q 'dataset or --pack'"
desc="mission --pack refuses a maze pack with a reason"
check bash -c "'$xdtool' mission --pack '$(dirname "$pack")/../pointmaze-medium-stitch.xdp' --pois 4 --seed 1 --out '$out/m' 2>&1 | grep -q drone"
exit $fail
