#!/usr/bin/env bash
# The whole test suite: setup; the release build with every CTest test; the real-time core
# (rtcore, planners, portable hal) again under ASan + UBSan; the libFuzzer targets (clang) for a
# bounded time each. CI (.ci/run) calls this script.
# Environment: XD_FUZZ_SECONDS (default 30) per fuzz target; XD_REQUIRE_VCAN=1 makes the
# vcan hardware-in-loop tests fail instead of skip when qemu or the kernel is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

bash tools/setup.sh

echo "== release build and tests"
cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"
ctest --preset release

echo "== sanitizers: the real-time core under ASan + UBSan"
cmake --preset debug-asan -DXD_BUILD_HOST=OFF >/dev/null
cmake --build --preset debug-asan -j "$jobs"
ctest --preset debug-asan

echo "== fuzz targets (${XD_FUZZ_SECONDS:-30} s each)"
cmake --preset fuzz -DXD_FUZZ_SECONDS="${XD_FUZZ_SECONDS:-30}" >/dev/null
cmake --build --preset fuzz -j "$jobs"
ctest --preset fuzz
