#!/usr/bin/env bash
# Runs the README's results table: every shipped pack x {xdiffuser, cd, graph} over the OGBench
# tasks with noise (5 tasks x EPISODES x SEEDS), and prints a markdown table next to the paper's
# numbers. JSON per run goes to out/results/. cd (40 samples per plan, CompDiffuser's setting)
# is ~40x slower per plan than xdiffuser, so CD_SEEDS can be set lower; the table says what ran.
#
# usage: tools/eval/results_table.sh [PACK ...]     (default: packs/*.xdp)
#   SKIP_EXISTING=1 keeps the JSON of runs already in out/results/ (e.g. to only print the table)
# environment: XDTOOL (default build/release/tools/xdtool), EPISODES (20), SEEDS (5),
#              CD_SEEDS (= SEEDS), CD_EPISODES (= EPISODES)
set -euo pipefail
cd "$(dirname "$0")/../.."
XDTOOL=${XDTOOL:-build/release/tools/xdtool}
EPISODES=${EPISODES:-20}
SEEDS=${SEEDS:-5}
CD_SEEDS=${CD_SEEDS:-$SEEDS}
CD_EPISODES=${CD_EPISODES:-$EPISODES}
mkdir -p out/results
packs=("$@")
[ ${#packs[@]} -gt 0 ] || packs=(packs/*.xdp)

for pack in "${packs[@]}"; do
  name=$(basename "$pack" .xdp)
  for method in xdiffuser graph cd; do
    seeds=$SEEDS; episodes=$EPISODES
    [ "$method" = cd ] && seeds=$CD_SEEDS && episodes=$CD_EPISODES
    json=out/results/$name-$method.json
    if [ -n "${SKIP_EXISTING:-}" ] && [ -f "$json" ]; then continue; fi
    echo "== $name $method ($seeds seeds x 5 tasks x $episodes episodes)" >&2
    "$XDTOOL" eval --pack "$pack" --tasks --episodes "$episodes" --seeds "$seeds" --method "$method" \
      --json "$json" --quiet >&2
  done
done

/usr/bin/python3 - "${packs[@]}" <<'PY'
import json, os, sys
# The paper's numbers (success %, mean +- std over seeds) for the closest environment it reports.
paper = {
    "pointmaze-giant-stitch": ("PointMaze Stitch Giant", "100±0", "68±3", "–"),
    "pointmaze-large-stitch": ("PointMaze Stitch Large (CD: CompDiffuser)", "–", "100", "–"),
    "pointmaze-medium-stitch": ("PointMaze Stitch Medium (CD: CompDiffuser)", "–", "100", "–"),
    "pointmaze-large-explore": ("AntMaze Explore Large", "98.5±0.5", "27±1", "77±1.4 (AntMaze Large stitch)"),
    "pointmaze-giant-explore": ("no giant explore in the paper", "–", "–", "6±0 (AntMaze Giant stitch)"),
}
def load(name, method):
    path = f"out/results/{name}-{method}.json"
    return json.load(open(path)) if os.path.exists(path) else None
def cell(r):
    if r is None:
        return "not run"
    return f"{100*r['success_rate_mean_over_seeds']:.1f}±{100*r['success_rate_std_over_seeds']:.1f} ({r['episodes']} ep)"
def ratio(r):
    return f"{r['steps_over_optimal_mean']:.2f}x" if r and r.get('steps_over_optimal_mean') else "–"
def jerk(r):
    return f"{r['mean_squared_jerk']:.0f}" if r and 'mean_squared_jerk' in r else "–"
print("| pack | xdiffuser | cd (N=40) | graph | steps / optimum: xdiffuser, graph | jerk m²/s⁶: xdiffuser, graph | plan p50/p99 ms (xdiffuser) | paper: env | XDiffuser | CD | graph-only |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for pack in sys.argv[1:]:
    name = os.path.basename(pack)[:-4]
    xd, cd, gr = load(name, "xdiffuser"), load(name, "cd"), load(name, "graph")
    lat = f"{xd['latency_ms']['p50']:.1f}/{xd['latency_ms']['p99']:.1f}" if xd else "–"
    p = paper.get(name, ("–", "–", "–", "–"))
    print(f"| {name} | {cell(xd)} | {cell(cd)} | {cell(gr)} | {ratio(xd)}, {ratio(gr)} | {jerk(xd)}, {jerk(gr)} | {lat} | {p[0]} | {p[1]} | {p[2]} | {p[3]} |")
PY
