#!/usr/bin/env bash
# The vcan runner's skip contract, without booting anything: a missing kernel or qemu is a skip
# (77), and with XD_REQUIRE_VCAN=1 it is a failure (1).
set -u
runner="$(dirname "$0")/run_vcan_test.sh"
empty="$(mktemp -d)"
trap 'rm -rf "$empty"' EXIT
fails=0
expect() {
  local want="$1" what="$2"; shift 2
  "$@" >/dev/null 2>&1
  local got=$?
  if [ "$got" = "$want" ]; then echo "PASS $what (exit $got)"; else echo "FAIL $what: exit $got, want $want"; fails=1; fi
}
expect 77 "no kernel -> skip" env XD_KERNEL_DIR="$empty" XD_REQUIRE_VCAN=0 "$runner" /nonexistent t
# No qemu: a skip, or a failure when vcan is required (checked before any fetch).
expect 77 "no qemu -> skip" env XD_QEMU=xd-no-such-qemu XD_REQUIRE_VCAN=0 "$runner" /nonexistent t
expect 1 "no qemu + XD_REQUIRE_VCAN=1 -> fail" env XD_QEMU=xd-no-such-qemu XD_REQUIRE_VCAN=1 "$runner" /nonexistent t
exit $fails
