#!/usr/bin/env bash
# The whole test suite: setup; the release build with every CTest test; the tests labelled
# asan (rtcore, the whole plan call, hal, the daemon) again under ASan + UBSan; the libFuzzer
# targets (clang) for a bounded time each; the style check (tools/check_style.sh) after the release
# tests. CI (.ci/run) calls this script.
# The vcan hardware-in-loop tests need Debian's generic kernel: this script fetches it first
# (tests/hal/vcan/fetch_kernel.sh: `apt-get download` + `dpkg -x` into a cache, never installed),
# so a fresh machine runs them too.
# Environment: XD_FUZZ_SECONDS (default 30) per fuzz target; XD_REQUIRE_VCAN=1 makes the
# vcan hardware-in-loop tests fail instead of skip when qemu or the kernel is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

bash tools/setup.sh

echo "== test kernel for the vcan tests (fetched, never installed)"
if ! bash tests/hal/vcan/fetch_kernel.sh; then
  if [ "${XD_REQUIRE_VCAN:-0}" = "1" ]; then
    echo "run_tests: cannot fetch the test kernel and XD_REQUIRE_VCAN=1" >&2
    exit 1
  fi
  echo "run_tests: WARNING: no test kernel: the vcan tests will be skipped" >&2
fi

echo "== release build and tests"
cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"
ctest --preset release

echo "== style: clang-format on the last commit's changed lines, clang-tidy over rtcore/ planners/ hal/"
bash tools/check_style.sh HEAD~1 build/release

echo "== sanitizers: the plan call, the networks, the vehicle link and the daemon under ASan + UBSan"
# Host on (the synthetic packs come from the torch-free pack writer, the daemon tests need the
# Box2D vehicle), but only the binaries labelled asan are built: no LibTorch, no CGAL unit.
cmake --preset debug-asan -DXD_BUILD_HOST=ON >/dev/null
cmake --build --preset debug-asan -j "$jobs" --target xd_asan_tests
asan_failed=0
while read -r test_binary; do
  [ -n "$test_binary" ] || continue
  echo "-- $(basename "$test_binary")"
  "$test_binary" --gtest_brief=1 || asan_failed=1
done < build/debug-asan/asan_tests.txt
[ "$asan_failed" = 0 ] || { echo "run_tests: a test failed under ASan/UBSan" >&2; exit 1; }

echo "== fuzz targets (${XD_FUZZ_SECONDS:-30} s each)"
cmake --preset fuzz -DXD_FUZZ_SECONDS="${XD_FUZZ_SECONDS:-30}" >/dev/null
cmake --build --preset fuzz -j "$jobs"
ctest --preset fuzz
