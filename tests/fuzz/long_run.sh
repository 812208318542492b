#!/usr/bin/env bash
# Long fuzzing runs: every CTest test labelled fuzz (so a new target is never left out), each with
# its own flags and seed corpora as CTest runs it, for SECONDS or RUNS executions (default 10^7,
# the reference in docs/hardening.md), whichever comes first, one target after the other.
# Records executions, rate, CPU seconds, coverage and features per target in a table.
#   usage: tests/fuzz/long_run.sh [BUILD_DIR (default build/fuzz)] [SECONDS] [RUNS]
#   SECONDS defaults to $XD_FUZZ_SECONDS, else 3600; XD_FUZZ_ONLY=REGEX runs only the matching
#   tests (ctest -R), XD_FUZZ_EXCLUDE=REGEX leaves the matching ones out (ctest -E).
#   output: BUILD_DIR/fuzz-long-run.md, or $XD_FUZZ_REPORT (so that two runs, one per core, can
#   share a build), and each target's log and any crash input next to it in BUILD_DIR.
#   XD_FUZZ_MAX_LEN=N replaces the tests' -max_len (the pack fuzzer's 256 KB keeps a large
#   regression input whole for CI's short runs; a long run on small packs wants less).
#   A sanitizer report that did not stop the fuzzer (a build without -fno-sanitize-recover)
#   still counts as a finding.
# Build first: cmake --preset fuzz && cmake --build --preset fuzz
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build/fuzz}"
seconds="${2:-${XD_FUZZ_SECONDS:-3600}}"
runs="${3:-10000000}"
out="${XD_FUZZ_REPORT:-$build/fuzz-long-run.md}"
select=()
[ -n "${XD_FUZZ_ONLY:-}" ] && select+=(-R "$XD_FUZZ_ONLY")
[ -n "${XD_FUZZ_EXCLUDE:-}" ] && select+=(-E "$XD_FUZZ_EXCLUDE")

# One line per test: its name, then its command (binary and arguments), tab-separated,
# with CTest's -max_total_time replaced by this run's limits.
mapfile -t lines < <(ctest --test-dir "$build" -L '^fuzz$' "${select[@]}" --show-only=json-v1 | XD_MAX_LEN="${XD_FUZZ_MAX_LEN:-}" python3 -c '
import json, os, sys
max_len = os.environ["XD_MAX_LEN"]
for t in json.load(sys.stdin)["tests"]:
    cmd = [a for a in t["command"] if not a.startswith("-max_total_time=")]
    if max_len:
        cmd = [a for a in cmd if not a.startswith("-max_len=")] + ["-max_len=" + max_len]
    print("\t".join([t["name"]] + cmd))
')
[ "${#lines[@]}" -gt 0 ] || { echo "long_run: no fuzz tests in $build (configure the fuzz preset)" >&2; exit 1; }

commit="$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- . 2>/dev/null || echo '+changes')"
{
  echo "# Fuzzing long run (commit $commit, at most ${seconds} s or ${runs} runs per target)"
  echo
  echo "| target | executions | exec/s | CPU s | coverage (edges) | features | corpus | crashes |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|"
} > "$out"
for line in "${lines[@]}"; do
  IFS=$'\t' read -r -a cmd <<< "$line"
  t="${cmd[0]}"
  cmd=("${cmd[@]:1}")
  [ -x "${cmd[0]}" ] || { echo "long_run: ${cmd[0]} missing (build the fuzz preset)" >&2; exit 1; }
  log="$build/fuzz-long-run-$t.log"
  # A crash, leak or timeout input lands next to the log, not in the working directory.
  run=("${cmd[0]}" -max_total_time="$seconds" -runs="$runs" -artifact_prefix="$build/fuzz-long-run-$t-" "${cmd[@]:1}")
  echo "long_run: $t: ${run[*]}" > "$log"
  set +e
  /usr/bin/time -f 'long_run_cpu_s: %U %S' "${run[@]}" >> "$log" 2>&1
  rc=$?
  set -e
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n1)"
  rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n1)"
  cpu="$(sed -n 's/^long_run_cpu_s: //p' "$log" | tail -n1 | awk '{ printf "%.0f", $1 + $2 }')"
  cov="$(grep -o 'cov: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2)"
  ft="$(grep -o 'ft: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2)"
  units="$(grep -o 'corp: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2)"
  crashes=0
  [ "$rc" -ne 0 ] && crashes="1 (exit $rc, see $log)"
  reports="$(grep -c 'runtime error:\|ERROR: AddressSanitizer' "$log" || true)"
  [ "$reports" -gt 0 ] && crashes="$reports sanitizer report(s), see $log"
  echo "| $t | ${execs:-?} | ${rate:-?} | ${cpu:-?} | ${cov:-?} | ${ft:-?} | ${units:-?} | $crashes |" >> "$out"
  echo "long_run: $t: ${execs:-?} executions, cov ${cov:-?}, exit $rc"
done
cat "$out"
