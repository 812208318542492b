#!/usr/bin/env bash
# The firmware's plans equal the x86 build's, bit for bit: every "xd-plan" line the Cortex-M7
# image prints under QEMU must be the row of packs/plan_hashes.tsv for the same pack and task
# (that file is checked against the x86 build by the plan_hashes_pinned test).
#
#   tools/timing/firmware_hashes_test.sh FIRMWARE.elf
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
out=$(bash "$root/tools/timing/firmware_run.sh" "$1") || exit $?
echo "$out"
rows=$(awk '$1 == "xd-plan" {
  row = ""
  for (i = 2; i <= NF; ++i) { split($i, kv, "="); row = row (i == 2 ? kv[2] ".xdp" : "\t" kv[2]) }
  print row
}' <<<"$out")
count=$(grep -c . <<<"$rows" || true)
[[ "$count" -eq 5 ]] || { echo "firmware: expected 5 plans, got $count" >&2; exit 1; }
pack=$(head -1 <<<"$rows" | cut -f1)
pinned=$(grep -P "^\Q$pack\E\t" "$root/packs/plan_hashes.tsv" || true)
if [[ "$rows" != "$pinned" ]]; then
  echo "firmware: Cortex-M7 plans differ from x86 (packs/plan_hashes.tsv):" >&2
  diff <(echo "$pinned") <(echo "$rows") >&2 || true
  exit 1
fi
echo "firmware: 5 plans of $pack bit-identical to x86"
