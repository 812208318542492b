#!/usr/bin/env bash
# Pinned plan hashes of every shipped maze pack (packs/plan_hashes.tsv; packs/*.xdp and
# packs/students/*.xdp): the five OGBench tasks of
# each pack's maze, fixed starts/goals, seed = task, the onboard int8 xdiffuser with one sample,
# planned by the C example (xd_plan_tasks, the same code the Cortex-M7 firmware runs).
#
#   tools/timing/plan_hashes.sh check BUILD_DIR   exit 1 and print the difference if any hash moved
#   tools/timing/plan_hashes.sh write BUILD_DIR   regenerate packs/plan_hashes.tsv (after retraining)
#
# A changed hash means plans changed: explain it in the commit that rewrites the file.
set -euo pipefail
mode=${1:-}
build=${2:-}
root="$(cd "$(dirname "$0")/../.." && pwd)"
tool="$build/targets/c_example/xd_plan_tasks"
pinned="$root/packs/plan_hashes.tsv"
if [[ "$mode" != check && "$mode" != write ]] || [[ -z "$build" ]]; then
  echo "usage: $0 check|write BUILD_DIR" >&2
  exit 2
fi
[[ -x "$tool" ]] || { echo "plan_hashes: $tool not built (target xd_plan_tasks)" >&2; exit 2; }

# "xd-plan env=E task=T outcome=O steps=S hash=H" lines -> "pack<TAB>task<TAB>outcome<TAB>steps<TAB>hash"
to_rows() {
  awk -v pack="$1" '$1 == "xd-plan" {
    row = pack
    for (i = 3; i <= NF; ++i) { split($i, kv, "="); row = row "\t" kv[2] }
    print row
  }'
}

current=$(mktemp)
trap 'rm -f "$current"' EXIT
{
  echo "# pack	task	outcome	steps	hash   (regenerate: tools/timing/plan_hashes.sh write BUILD_DIR)"
  # packs/*.xdp by file name; the students shipped beside their teachers as students/NAME.
  for pack in "$root"/packs/*.xdp "$root"/packs/students/*.xdp; do
    [[ -f "$pack" ]] || continue
    name=${pack#"$root/packs/"}
    out=$("$tool" "$pack") || { echo "plan_hashes: xd_plan_tasks failed on $name:" >&2; echo "$out" >&2; exit 1; }
    to_rows "$name" <<<"$out"
  done
} >"$current"

if [[ "$mode" == write ]]; then
  cp "$current" "$pinned"
  echo "plan_hashes: wrote $(grep -vc '^#' "$pinned") rows to packs/plan_hashes.tsv"
  exit 0
fi
if ! diff -u "$pinned" "$current"; then
  echo "plan_hashes: plans differ from packs/plan_hashes.tsv (- pinned, + now)." >&2
  echo "If the change is intended (new packs, a planner change), rerun with 'write' and explain it." >&2
  exit 1
fi
echo "plan_hashes: $(grep -vc '^#' "$pinned") plans match packs/plan_hashes.tsv"
