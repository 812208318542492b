#!/usr/bin/env bash
# Deterministic timing: instruction counts per plan and per stage, worst case over the five
# OGBench tasks of each pack, checked against packs/timing/<pack>.tsv.
#
#   cortex-m7         the firmware images under QEMU -icount (xd_firmware.elf: the medium pack,
#                     arena unconstrained; xd_firmware_giant.elf: the giant pack in an STM32H7's
#                     2 MiB flash / 512 KiB arena); stages as the planner times them (validate,
#                     insert, search, waypoints, denoise, total) and the denoise stage split by the
#                     firmware's stage profile (denoise_layers, denoise_requantize,
#                     denoise_elementwise, denoise_sampler)
#   x86-64-callgrind  the C example under valgrind's callgrind, one dump per plan call
#                     (--dump-after=xd_planner_plan); stages = inclusive cost of
#                     RouteSearch::search (search), CompositionalSampler::sample (denoise), and
#                     the whole xd_planner_plan (total). Valgrind reports its own CPUID, so the
#                     kernel path (AVX2) and the count do not depend on the host CPU.
# Both counts repeat exactly run to run (measured: identical twice in a row).
#
#   tools/timing/timing.sh table BUILD_DIR              the table (stages, 480 MHz estimate, sizes, RAM)
#   tools/timing/timing.sh check TARGET BUILD_DIR [ELF] fail when a count exceeds its bound
#                                                       (cortex-m7: ELF, default xd_firmware.elf)
#   tools/timing/timing.sh write BUILD_DIR [MARGIN_%]   regenerate the bounds (default margin 10 %)
#
# check skips (77) when its tool (qemu / valgrind / the firmware image) is missing, and fails
# instead under XD_REQUIRE_FIRMWARE=1.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
mode=${1:-}
case "$mode" in
  table | write) build=${2:?BUILD_DIR}; margin=${3:-10} ;;
  check) target=${2:?TARGET}; build=${3:?BUILD_DIR}; check_elf=${4:-} ;;
  *) echo "usage: $0 table BUILD_DIR | check cortex-m7|x86-64-callgrind BUILD_DIR | write BUILD_DIR [MARGIN_%]" >&2; exit 2 ;;
esac
# The firmware images and the pack each embeds.
images=("$build/firmware/xd_firmware.elf" "$build/firmware/xd_firmware_giant.elf")
declare -A image_pack=([xd_firmware.elf]=pointmaze-medium-stitch.xdp [xd_firmware_giant.elf]=pointmaze-giant-stitch.xdp)
plan_tasks="$build/targets/c_example/xd_plan_tasks"

# 0 when the image ELF embeds exactly its pack (image_pack) as in packs/; else 1, with the
# reason: a stale image would time another pack.
firmware_pack_is_current() {
  local elf=$1 pack="$root/packs/${image_pack[$(basename "$1")]:-unknown}" begin end text_addr text_off dir
  begin=$(arm-none-eabi-nm "$elf" | awk '$3 == "xd_embedded_pack" { print $1 }')
  end=$(arm-none-eabi-nm "$elf" | awk '$3 == "xd_embedded_pack_end" { print $1 }')
  read -r text_addr text_off < <(arm-none-eabi-objdump -h "$elf" | awk '$2 == ".text" { print $4, $6 }')
  [[ -n "$begin" && -n "$end" && -n "$text_addr" ]] || { echo "timing: no embedded pack symbols in $elf" >&2; return 1; }
  dir=$(mktemp -d)
  tail -c +$((16#$text_off + 16#$begin - 16#$text_addr + 1)) "$elf" | head -c $((16#$end - 16#$begin)) >"$dir/embedded"
  if ! cmp -s "$dir/embedded" "$pack"; then
    rm -rf "$dir"
    echo "timing: $elf embeds another pack than $pack: rebuild the firmware (cmake --build BUILD_DIR) first" >&2
    return 1
  fi
  rm -rf "$dir"
}

skip() {
  if [[ "${XD_REQUIRE_FIRMWARE:-0}" == 1 ]]; then echo "timing: $1 (XD_REQUIRE_FIRMWARE=1)" >&2; exit 1; fi
  echo "timing: skipped: $1" >&2
  exit 77
}

# Rows "target<TAB>pack<TAB>stage<TAB>task<TAB>instructions" from one image's xd-stages and
# xd-denoise lines (the denoise split; its macs and ratios are not instruction counts).
measure_cortex_m7_image() {
  local out
  out=$(bash "$root/tools/timing/firmware_run.sh" "$1") || return $?
  awk '$1 == "xd-plan" { split($2, kv, "="); pack = kv[2] ".xdp" }
       $1 == "xd-stages" {
         split($2, t, "="); task = t[2]
         for (i = 4; i <= NF; ++i) { split($i, kv, "="); print "cortex-m7\t" pack "\t" kv[1] "\t" task "\t" kv[2] }
       }
       $1 == "xd-denoise" {
         split($2, t, "="); task = t[2]
         for (i = 4; i <= NF; ++i) {
           split($i, kv, "=")
           if (kv[1] != "macs" && kv[1] !~ /^mac_per/) print "cortex-m7\t" pack "\tdenoise_" kv[1] "\t" task "\t" kv[2]
         }
       }
       $1 == "xd-memory" { split($3, kv, "="); print "cortex-m7\t" pack "\tarena_high_water_bytes\t0\t" kv[2] }' <<<"$out"
}

# Every image that is built (the giant one may be absent in an old build directory).
measure_cortex_m7() {
  local elf found=0
  for elf in "${images[@]}"; do
    [[ -f "$elf" ]] || continue
    found=1
    measure_cortex_m7_image "$elf" || return $?
  done
  ((found)) || bash "$root/tools/timing/firmware_run.sh" "${images[0]}" >/dev/null
}

# The same rows from callgrind, one pack.
measure_x86_pack() {
  local pack=$1 dir name
  dir=$(mktemp -d)
  name=$(basename "$pack")
  valgrind --tool=callgrind --toggle-collect=xd_planner_plan --dump-after=xd_planner_plan \
    --callgrind-out-file="$dir/cg" "$plan_tasks" "$pack" >/dev/null 2>"$dir/log" ||
    { cat "$dir/log" >&2; rm -rf "$dir"; return 1; }
  for task in 1 2 3 4 5; do
    callgrind_annotate --inclusive=yes "$dir/cg.$task" 2>/dev/null | awk -v pack="$name" -v task="$task" '
      function count(s) { gsub(",", "", s); return s + 0 }
      /:xd_planner_plan / { print "x86-64-callgrind\t" pack "\ttotal\t" task "\t" count($1) }
      /:xd::planners::RouteSearch::search\(/ && !/lambda/ { print "x86-64-callgrind\t" pack "\tsearch\t" task "\t" count($1) }
      /:xd::planners::CompositionalSampler::sample\(/ { print "x86-64-callgrind\t" pack "\tdenoise\t" task "\t" count($1) }'
  done
  rm -rf "$dir"
}

measure_x86() {
  local pack
  for pack in "$root"/packs/*.xdp; do measure_x86_pack "$pack"; done
}

# Worst case over tasks: "target<TAB>pack<TAB>stage<TAB>worst"
worst() {
  awk -F'\t' '{ k = $1 "\t" $2 "\t" $3; if (!(k in w) || $5 > w[k]) w[k] = $5; if (!(k in o)) o[k] = n++ }
              END { for (k in o) ord[o[k]] = k; for (i = 0; i < n; ++i) print ord[i] "\t" w[ord[i]] }'
}

bounds_file() { echo "$root/packs/timing/${1%.xdp}.tsv"; }

case "$mode" in
  check)
    case "$target" in
      cortex-m7) rows=$(measure_cortex_m7_image "${check_elf:-${images[0]}}") || exit $? ;;
      x86-64-callgrind)
        command -v valgrind >/dev/null || skip "valgrind not installed"
        [[ -x "$plan_tasks" ]] || { echo "timing: $plan_tasks not built" >&2; exit 1; }
        rows=$(measure_x86) ;;
      *) echo "timing: unknown target $target" >&2; exit 2 ;;
    esac
    fail=0
    checked=0
    while IFS=$'\t' read -r tgt pack stage value; do
      file=$(bounds_file "$pack")
      bound=$(awk -F'\t' -v t="$tgt" -v s="$stage" '$1 == t && $2 == s { print $4 }' "$file" 2>/dev/null || true)
      if [[ -z "$bound" ]]; then
        echo "timing: no bound for $tgt $pack $stage in ${file#"$root"/}: regenerate with 'timing.sh write'" >&2
        fail=1
        continue
      fi
      checked=$((checked + 1))
      if ((value > bound)); then
        echo "timing: $tgt $pack $stage: $value > bound $bound" >&2
        fail=1
      else
        printf '  %-17s %-30s %-24s %12s <= %12s\n' "$tgt" "$pack" "$stage" "$value" "$bound"
      fi
    done < <(worst <<<"$rows")
    ((fail == 0)) || exit 1
    echo "timing: $checked counts within their bounds"
    ;;
  write)
    for elf in "${images[@]}"; do
      if [[ -f "$elf" ]]; then firmware_pack_is_current "$elf" || exit 1; fi
    done
    rows=$(measure_x86)
    if m7=$(measure_cortex_m7 2>/dev/null); then rows+=$'\n'"$m7"; else echo "timing: firmware not run: no cortex-m7 rows" >&2; fi
    mkdir -p "$root/packs/timing"
    for pack in "$root"/packs/*.xdp; do
      name=$(basename "$pack")
      {
        echo "# target	stage	worst_measured	bound   (instructions or bytes, worst of the 5 OGBench tasks; bound = worst + ${margin} %; regenerate: tools/timing/timing.sh write BUILD_DIR)"
        worst <<<"$rows" | awk -F'\t' -v p="$name" -v m="$margin" \
          '$2 == p { printf "%s\t%s\t%d\t%d\n", $1, $3, $4, int($4 * (100 + m) / 100 + 0.5) }'
      } >"$(bounds_file "$name")"
    done
    echo "timing: wrote packs/timing/*.tsv (margin ${margin} %)"
    ;;
  table)
    rows=""
    if [[ -f "${images[0]}" ]] && command -v qemu-system-arm >/dev/null; then rows=$(measure_cortex_m7); fi
    if command -v valgrind >/dev/null; then rows+=$'\n'"$(measure_x86)"; fi
    echo "Instructions per plan stage, worst case over the 5 OGBench tasks (fixed starts/goals, seed = task)."
    echo "Estimated time: Cortex-M7 at 480 MHz, ASSUMING 1 instruction per cycle (QEMU counts instructions,"
    echo "not cycles; a real M7 runs 0.5-2 instructions per cycle depending on memory wait states)."
    printf '%-17s %-28s %-10s %14s %12s\n' target pack stage instructions "ms@480MHz"
    worst <<<"$(grep . <<<"$rows")" | awk -F'\t' '$3 != "arena_high_water_bytes" {
      if ($1 == "cortex-m7") printf "%-17s %-28s %-10s %14d %12.2f\n", $1, $2, $3, $4, $4 / 480e3
      else printf "%-17s %-28s %-10s %14d %12s\n", $1, $2, $3, $4, "-" }'
    for elf in "${images[@]}"; do
      [[ -f "$elf" ]] || continue
      echo
      echo "Cortex-M7 image $(basename "$elf") (arm-none-eabi-size -A; the pack is in .text as read-only data):"
      arm-none-eabi-size -A "$elf" | awk '$1 == ".text" || $1 == ".data" || $1 == ".bss" || $1 == ".arena" {
        printf "  %-8s %10d bytes\n", $1, $2 }'
      pack_begin=$(arm-none-eabi-nm "$elf" | awk '$3 == "xd_embedded_pack" { print $1 }')
      pack_end=$(arm-none-eabi-nm "$elf" | awk '$3 == "xd_embedded_pack_end" { print $1 }')
      echo "  (of .text, the embedded pack: $((16#$pack_end - 16#$pack_begin)) bytes; code and other constants: the rest)"
      awk -F'\t' -v p="${image_pack[$(basename "$elf")]}" '$2 == p && $3 == "arena_high_water_bytes" {
        printf "  RAM: planner arena high-water mark %d bytes (of the .arena buffer)\n", $5 }' <<<"$rows"
    done
    ;;
esac
