#!/usr/bin/env bash
# Regenerates the measured tables of docs/results.md: each section runs its commands, writes
# its table to out/results/sections/NAME.md, and replaces the text between
# <!-- table:NAME --> and <!-- /table:NAME --> in docs/results.md (the prose around the tables,
# the conditions and the analysis, is written by hand and stays). Run it on an idle machine:
# the latency columns are wall-clock figures.
#
# usage: tools/results/make_results.sh [SECTION ...]
#   sections: goal-reaching multi-agent drone timing bench    (default: all, ~1.5 h on 2 cores)
# environment: XDTOOL (default build/release/tools/xdtool), BUILD (default build/release),
#   the goal-reaching section's EPISODES, SEEDS, CD_EPISODES, CD_SEEDS (tools/eval/results_table.sh;
#   defaults here 10, 2, 20, 1: 100 episodes per cell).
set -euo pipefail
cd "$(dirname "$0")/../.."
XDTOOL=${XDTOOL:-build/release/tools/xdtool}
BUILD=${BUILD:-build/release}
sections_dir=out/results/sections
mkdir -p "$sections_dir"
sections=("$@")
[ ${#sections[@]} -gt 0 ] || sections=(goal-reaching multi-agent drone timing bench)

goal_reaching() {
  EPISODES=${EPISODES:-10} SEEDS=${SEEDS:-2} CD_EPISODES=${CD_EPISODES:-20} CD_SEEDS=${CD_SEEDS:-1} \
    XDTOOL="$XDTOOL" bash tools/eval/results_table.sh packs/pointmaze-*.xdp
}

multi_agent() {
  local pack=packs/pointmaze-medium-stitch.xdp out=out/results/multi-agent
  mkdir -p "$out"
  for n in 2 3 4 6 8; do
    local seeds=1
    [ "$n" = 4 ] || [ "$n" = 8 ] && seeds=3
    "$XDTOOL" eval --pack "$pack" --tasks --agents "$n" --method pp-xdiffuser --episodes 20 \
      --seeds "$seeds" --json "$out/pp-xdiffuser-$n.json" --quiet >&2
    "$XDTOOL" eval --pack "$pack" --tasks --agents "$n" --method xdiffuser --episodes 20 \
      --seeds 1 --json "$out/xdiffuser-$n.json" --quiet >&2
  done
  /usr/bin/python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
paper = {2: "88 / 38 / 65", 3: "73 / 3 / 30", 4: "58 / 0 / 13"}
print("| agents | pp-xdiffuser | contact episodes | plan p99 ms (search / denoise p99) | naive xdiffuser | paper: XDiffuser / CD / CDGS (AntMaze medium) |")
print("|---|---|---|---|---|---|")
for n in (2, 3, 4, 6, 8):
    pp = json.load(open(f"{out}/pp-xdiffuser-{n}.json"))
    nv = json.load(open(f"{out}/xdiffuser-{n}.json"))
    print(f"| {n} | {100*pp['success_rate']:.0f} % ({pp['episodes']} ep) | {pp['contact_episodes']} | "
          f"{pp['latency_ms']['p99']:.1f} ({pp['search_ms']['p99']:.1f} / {pp['denoise_ms']['p99']:.1f}) | "
          f"{100*nv['success_rate']:.0f} % ({nv['episodes_with_contact']} with contact) | {paper.get(n, '–')} |")
PY
}

drone() {
  local pack=packs/drone/drone-bridge-s1.xdp out=out/results/drone
  mkdir -p "$out"
  for method in xdiffuser graph; do
    "$XDTOOL" survey --pack "$pack" --method "$method" --json "$out/$method.json" >&2
  done
  /usr/bin/python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
x, g = (json.load(open(f"{out}/{m}.json")) for m in ("xdiffuser", "graph"))
def tracking(r):
    runs = r["runs"]
    return sum(run["tracking_error_mean_m"] for run in runs) / len(runs)
def gap(v):
    return "–" if v is None else f"+{100*v:.2f} %"
print("| n POIs | xdiffuser coverage | graph coverage | longest contact, s (x / g) | onboard tour vs Held–Karp | tour ms p99 | plan ms p99 per window |")
print("|---|---|---|---|---|---|---|")
for n in sorted(x["per_n"], key=int):
    a, b = x["per_n"][n], g["per_n"][n]
    print(f"| {n} | {100*a['coverage_mean']:.1f} % | {100*b['coverage_mean']:.1f} % | "
          f"{a['longest_contact_s_max']:.2f} / {b['longest_contact_s_max']:.2f} | {gap(a.get('held_karp_gap_mean'))} | "
          f"{a['tour_ms_p99']:.0f} | {a['plan_ms_p99']:.1f} |")
print(f"| mean | **{100*x['coverage_mean']:.1f} %** | **{100*g['coverage_mean']:.1f} %** | | | | |")
print()
print(f"Mean tracking error: xdiffuser {tracking(x):.3f} m, graph {tracking(g):.3f} m.")
PY
}

timing() {
  echo '```'
  echo "\$ tools/timing/timing.sh table $BUILD"
  bash tools/timing/timing.sh table "$BUILD"
  echo '```'
}

bench() {
  echo '```'
  echo "\$ xdtool bench --pack packs/pointmaze-giant-stitch.xdp --repeats 4"
  "$XDTOOL" bench --pack packs/pointmaze-giant-stitch.xdp --repeats 4
  echo '```'
}

for section in "${sections[@]}"; do
  case "$section" in
    goal-reaching) fn=goal_reaching ;;
    multi-agent) fn=multi_agent ;;
    drone) fn=drone ;;
    timing) fn=timing ;;
    bench) fn=bench ;;
    *) echo "make_results: unknown section '$section'" >&2; exit 1 ;;
  esac
  echo "== $section" >&2
  "$fn" > "$sections_dir/$section.md.tmp"
  mv "$sections_dir/$section.md.tmp" "$sections_dir/$section.md"
  /usr/bin/python3 - docs/results.md "$section" "$sections_dir/$section.md" <<'PY'
import os, sys
doc, name, table_path = sys.argv[1:]
text = open(doc).read()
begin, end = f"<!-- table:{name} -->", f"<!-- /table:{name} -->"
if begin not in text or end not in text:
    sys.exit(f"make_results: {doc} has no {begin} ... {end}")
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
table = open(table_path).read().rstrip("\n")
tmp = doc + ".tmp"
open(tmp, "w").write(f"{head}{begin}\n{table}\n{end}{tail}")
os.replace(tmp, doc)
PY
done
echo "make_results: docs/results.md updated (${sections[*]})" >&2
