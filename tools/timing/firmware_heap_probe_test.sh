#!/usr/bin/env bash
# The firmware's link-time heap check works: a probe that calls malloc must fail to link with
# the linker script's message.   tools/timing/firmware_heap_probe_test.sh FIRMWARE_BUILD_DIR
set -uo pipefail
dir=${1:?usage: firmware_heap_probe_test.sh FIRMWARE_BUILD_DIR}
if [[ ! -f "$dir/build.ninja" && ! -f "$dir/Makefile" ]]; then
  [[ "${XD_REQUIRE_FIRMWARE:-0}" == 1 ]] && { echo "firmware build dir $dir missing" >&2; exit 1; }
  echo "firmware: skipped: $dir not configured (no arm-none-eabi toolchain)" >&2
  exit 77
fi
log=$(cmake --build "$dir" --target xd_heap_probe 2>&1)
rc=$?
if [[ $rc -eq 0 ]]; then
  echo "firmware: the malloc probe linked: the heap check is not working" >&2
  exit 1
fi
if ! grep -q "a heap function (malloc/free/new/_sbrk) is linked in" <<<"$log"; then
  echo "firmware: the probe failed for another reason:" >&2
  echo "$log" >&2
  exit 1
fi
echo "firmware: a malloc call fails the firmware link, as it must"
