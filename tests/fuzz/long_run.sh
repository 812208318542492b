#!/usr/bin/env bash
# Long fuzzing runs: every libFuzzer target for SECONDS (default 3600) or RUNS executions
# (default 10^7, the reference in docs/hardening.md), whichever comes first, one target after
# the other on one core each. Records executions, coverage and features per target in a table.
#   usage: tests/fuzz/long_run.sh [BUILD_DIR (default build/fuzz)] [SECONDS] [RUNS]
#   output: BUILD_DIR/fuzz-long-run.md (and each target's log next to it)
# Build first: cmake --preset fuzz && cmake --build --preset fuzz
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build/fuzz}"
seconds="${2:-3600}"
runs="${3:-10000000}"
out="$build/fuzz-long-run.md"
targets=(fuzz_blob_reader fuzz_can_decoder fuzz_candump_parse fuzz_planner_pack fuzz_sim_io fuzz_inspection_mission
  fuzz_iris fuzz_inspect_inputs)
{
  echo "# Fuzzing long run ($(date -u +%Y-%m-%dT%H:%MZ), at most ${seconds} s or ${runs} runs per target)"
  echo
  echo "| target | executions | exec/s | coverage (edges) | features | corpus | crashes |"
  echo "|---|---:|---:|---:|---:|---:|---:|"
} > "$out"
for t in "${targets[@]}"; do
  bin="$build/tests/fuzz/$t"
  [ -x "$bin" ] || { echo "long_run: $bin missing (build the fuzz preset)" >&2; exit 1; }
  corpus="$build/tests/fuzz/corpus/$t"
  mkdir -p "$corpus"
  extra=()
  seeds=("tests/fuzz/corpus/$t")
  if [ "$t" = fuzz_planner_pack ]; then extra=(-max_len=2097152 -timeout=60); seeds+=(packs); fi
  log="$build/fuzz-long-run-$t.log"
  set +e
  "$bin" -max_total_time="$seconds" -runs="$runs" -rss_limit_mb=2048 -print_final_stats=1 "${extra[@]}" \
    "$corpus" "${seeds[@]}" > "$log" 2>&1
  rc=$?
  set -e
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n1)"
  rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n1)"
  cov="$(grep -o 'cov: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2)"
  ft="$(grep -o 'ft: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2)"
  units="$(grep -o 'corp: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2)"
  crashes=0
  [ "$rc" -ne 0 ] && crashes=1
  echo "| $t | ${execs:-?} | ${rate:-?} | ${cov:-?} | ${ft:-?} | ${units:-?} | $crashes |" >> "$out"
  echo "long_run: $t: ${execs:-?} executions, cov ${cov:-?}, exit $rc"
done
cat "$out"
