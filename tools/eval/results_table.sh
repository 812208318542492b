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
def cell(name, method):
    path = f"out/results/{name}-{method}.json"
    if not os.path.exists(path):
        return "not run", ""
    r = json.load(open(path))
    s = f"{100*r['success_rate_mean_over_seeds']:.1f}±{100*r['success_rate_std_over_seeds']:.1f}"
    lat = f"{r['latency_ms']['p50']:.1f}/{r['latency_ms']['p99']:.1f}"
    return s + f" ({r['episodes']} ep)", lat
print("| pack | xdiffuser | cd (N=40) | graph | plan p50/p99 ms (xdiffuser) | paper: env | XDiffuser | CD | graph-only |")
print("|---|---|---|---|---|---|---|---|---|")
for pack in sys.argv[1:]:
    name = os.path.basename(pack)[:-4]
    xd, lat = cell(name, "xdiffuser")
    cd, _ = cell(name, "cd")
    gr, _ = cell(name, "graph")
    p = paper.get(name, ("–", "–", "–", "–"))
    print(f"| {name} | {xd} | {cd} | {gr} | {lat} | {p[0]} | {p[1]} | {p[2]} | {p[3]} |")
PY
