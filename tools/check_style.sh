#!/usr/bin/env bash
# The habits that keep the code clean, as one script the test run calls:
#   1. format: clang-format (.clang-format, today's style) on the lines changed since BASE;
#      the tree predates the file, so only changed lines are held to it (no mass reformat).
#   2. clang-tidy (.clang-tidy: bugprone-*, performance-*, cert-err33-c) over every source of
#      rtcore/, planners/ and hal/, with the release build's compile_commands.json.
# usage: tools/check_style.sh [BASE (default: the merge base with main, else HEAD~1)] [BUILD_DIR]
# exit 0 clean, 1 findings (printed), 2 a tool missing (tools/setup.sh installs them).
set -uo pipefail
cd "$(dirname "$0")/.."
base="${1:-$(git merge-base HEAD main 2>/dev/null || git rev-parse HEAD~1)}"
build="${2:-build/release}"
for tool in clang-format clang-tidy git-clang-format; do
  command -v "$tool" >/dev/null || { echo "check_style: $tool not installed (tools/setup.sh)"; exit 2; }
done
status=0

echo "== format (lines changed since $(git rev-parse --short "$base"))"
diff="$(git clang-format --quiet --diff "$base" -- '*.cc' '*.h' 2>&1)"
if [ -n "$diff" ] && ! grep -q "^no modified files to format\|^clang-format did not modify" <<< "$diff"; then
  echo "$diff"
  echo "check_style: format: run 'git clang-format $base' to fix"
  status=1
else
  echo "format: clean"
fi

echo "== clang-tidy (rtcore/ planners/ hal/)"
[ -s "$build/compile_commands.json" ] || { echo "check_style: no $build/compile_commands.json (build first)"; exit 2; }
files=$(git ls-files 'rtcore/src/*.cc' 'rtcore/src/**/*.cc' 'planners/src/*.cc' 'hal/src/*.cc' | sort -u)
out="$(printf '%s\n' $files | xargs -P "$(nproc)" -n 4 clang-tidy -p "$build" --quiet --extra-arg=-Wno-unknown-warning-option 2>/dev/null)"
findings="$(grep -E "(warning|error):" <<< "$out" | grep -v "^[0-9]* warnings\? generated" | sort -u)"
if [ -n "$findings" ]; then
  echo "$findings"
  echo "check_style: clang-tidy: $(wc -l <<< "$findings") finding(s)"
  status=1
else
  echo "clang-tidy: clean ($(wc -w <<< "$files") files)"
fi
exit $status
