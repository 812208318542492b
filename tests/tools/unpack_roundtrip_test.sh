#!/usr/bin/env bash
# `xdtool unpack` round trip: a tiny pack trained on the synthetic corridor, unpacked to float
# files, re-exported from them with the same graph. The networks' int8 weights must come back
# as they were: only the activation calibration (recomputed through the dequantized floats) may
# move, a few hundred bytes of each network section, and both packs keep their parity.
# usage: unpack_roundtrip_test.sh XDTOOL
set -u
xdtool="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
data=synthetic:corridor:60
fails=0
check() {  # check WHAT CONDITION...
  local what="$1"; shift
  if "$@"; then echo "PASS $what"; else echo "FAIL $what"; fails=1; fi
}
"$xdtool" train-tdr --data $data --run "$work/a" --steps 30 --quiet >/dev/null &&
  "$xdtool" build-graph --data $data --run "$work/a" --n 200 --k 8 >/dev/null &&
  "$xdtool" train-denoiser --data $data --run "$work/a" --steps 30 --quiet >/dev/null &&
  "$xdtool" export --data $data --run "$work/a" --out "$work/p1.xdp" >/dev/null || { echo "FAIL training"; exit 1; }

out="$("$xdtool" unpack --pack "$work/p1.xdp" --run "$work/b")"; rc=$?
echo "$out"
check "unpack exits 0" test $rc = 0
check "unpack keeps the TDR's and the denoiser's step counts" \
  test "$(printf '%s\n' "$out" | grep -c '"steps":30}')" = 2
cp "$work/a/graph.xdg" "$work/b/"
check "re-export from the unpacked floats" "$xdtool" export --data $data --run "$work/b" --out "$work/p2.xdp"
check "the re-exported pack opens" "$xdtool" inspect "$work/p2.xdp"

# Differing bytes per section, by the offsets `inspect` lists ("NAME  SIZE bytes at offset O").
section_diff() {  # section_diff NAME -> "DIFFERING SIZE" (bytes inside that section)
  local off size
  read -r size off < <("$xdtool" inspect "$work/p1.xdp" | awk -v n="$1" '$1 == n { print $2, $6 }')
  cmp -l "$work/p1.xdp" "$work/p2.xdp" | awk -v lo="$off" -v hi="$((off + size))" -v size="$size" \
    '$1 - 1 >= lo && $1 - 1 < hi { c++ } END { print c + 0, size }'
}
for s in TDRN DNSN; do
  read -r d size < <(section_diff $s)
  echo "$s: $d of $size bytes differ"
  check "$s: the int8 weights came back (under 1 % of the section differs: the calibration)" \
    test $((d * 100)) -lt "$size"
done
read -r d size < <(section_diff GRPH)
check "the graph section is byte-identical ($size bytes)" test "$d" = 0
check "a directory is refused as a pack" sh -c "! '$xdtool' unpack --pack '$work' --run '$work/c' 2>/dev/null"
exit $fails
