#!/usr/bin/env bash
# The DBC check against candied (dbc_interop.js). Installs candied, pinned, into WORK_DIR (a
# build-tree folder), once, then runs the check. Exit 77 (CTest: skipped) without node or npm,
# unless XD_REQUIRE_NODE=1 (CI), where it fails. tools/setup.sh installs Debian's nodejs and npm.
# usage: run_dbc_interop.sh XD_CAN_VECTORS DBC_FILE WORK_DIR
set -euo pipefail
vectors=$1
dbc=$2
work=$3
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "dbc interop: node or npm missing (tools/setup.sh installs them)"
  [ "${XD_REQUIRE_NODE:-0}" = 1 ] && exit 1
  exit 77
fi
mkdir -p "$work"
if [ ! -f "$work/node_modules/candied/package.json" ]; then
  echo "dbc interop: npm install candied 2.2.0 into $work"
  npm install --prefix "$work" --no-audit --no-fund --loglevel=error candied@2.2.0
fi
NODE_PATH="$work/node_modules" node "$here/dbc_interop.js" "$vectors" "$dbc"
