#!/usr/bin/env bash
# Runs the Cortex-M7 firmware under QEMU (mps2-an500, -icount shift=6: every instruction is
# 64 ns of virtual time, so the firmware's instruction clock is exact and repeatable) and
# writes its semihosting output to stdout. Shared by the firmware and timing tests.
#
#   tools/timing/firmware_run.sh FIRMWARE.elf
#
# Exit 77 (CTest skip) with the reason when the image or qemu-system-arm is missing, unless
# XD_REQUIRE_FIRMWARE=1 (CI), which turns every skip into a failure.
set -euo pipefail
elf=${1:?usage: firmware_run.sh FIRMWARE.elf}

skip() {
  if [[ "${XD_REQUIRE_FIRMWARE:-0}" == 1 ]]; then
    echo "firmware: $1 (XD_REQUIRE_FIRMWARE=1: failing instead of skipping)" >&2
    exit 1
  fi
  echo "firmware: skipped: $1" >&2
  exit 77
}

command -v qemu-system-arm >/dev/null || skip "qemu-system-arm not installed (Debian package qemu-system-arm)"
[[ -f "$elf" ]] || skip "$elf not built (needs arm-none-eabi-gcc and libstdc++-arm-none-eabi-newlib; see docs/firmware.md)"

out=$(mktemp)
trap 'rm -f "$out"' EXIT
rc=0
timeout 600 qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
  -chardev file,id=semi,path="$out" -semihosting-config enable=on,target=native,chardev=semi \
  -icount shift=6,align=off,sleep=off -kernel "$elf" >/dev/null 2>&1 || rc=$?
cat "$out"
if [[ $rc -ne 0 ]]; then
  echo "firmware: qemu exited with $rc (124: timeout; 90: hard fault; 91: XD_CHECK; 1: a plan failed)" >&2
  exit 1
fi
