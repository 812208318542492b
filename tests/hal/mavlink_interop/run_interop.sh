#!/usr/bin/env bash
# The MAVLink wire check against node-mavlink (interop.js). Installs the two npm packages, pinned,
# into WORK_DIR (a build-tree folder: nothing test-only lands in the source tree or globally),
# once, then runs the check. Exit 77 (CTest: skipped) without node or npm, unless
# XD_REQUIRE_NODE=1 (CI), where it fails. tools/setup.sh installs Debian's nodejs and npm.
# usage: run_interop.sh XD_MAVLINK_VECTORS WORK_DIR
set -euo pipefail
vectors=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "mavlink interop: node or npm missing (tools/setup.sh installs them)"
  [ "${XD_REQUIRE_NODE:-0}" = 1 ] && exit 1
  exit 77
fi
mkdir -p "$work"
if [ ! -f "$work/node_modules/node-mavlink/package.json" ]; then
  echo "mavlink interop: npm install node-mavlink 2.3.0, mavlink-mappings 1.0.21-20250824-1 into $work"
  npm install --prefix "$work" --no-audit --no-fund --loglevel=error \
    node-mavlink@2.3.0 mavlink-mappings@1.0.21-20250824-1
fi
NODE_PATH="$work/node_modules" node "$here/interop.js" "$vectors" "$work"
