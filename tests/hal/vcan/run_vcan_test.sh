#!/usr/bin/env bash
# Runs one test binary inside a QEMU VM that has a real vcan0 (Debian's generic kernel: this
# host's kernel has no CAN). One VM boot per test; ~3 s under TCG.
#
# usage: run_vcan_test.sh INITRAMFS.cpio TEST_BINARY_NAME [ARG...]
#   (the binary must be in the initramfs /bin; args may not contain spaces or commas)
# env:
#   XD_KERNEL_DIR     kernel cache (default ${XDG_CACHE_HOME:-$HOME/.cache}/xdiffuser/kernel),
#                     filled by fetch_kernel.sh
#   XD_REQUIRE_VCAN=1 a missing qemu or kernel is a failure (exit 1), not a skip (exit 77);
#                     the kernel is then fetched if it is missing
#   XD_HIL_LOG_DIR    where to write <name>.candump.log and <name>.console.log (default: cwd)
#   XD_HIL_LOG_NAME   <name> of those logs (default: the test binary's name; CTest: the test's)
#   XD_VM_TIMEOUT_S   wall-clock limit for the VM (default 240)
#   XD_QEMU           the qemu binary (default qemu-system-x86_64)
#   XD_VCAN_FILES     host files the test needs, ':'-separated; they appear as /data/<name> in
#                     the VM. A missing one is a skip (77) naming it, even with XD_REQUIRE_VCAN=1
#                     (packs are built by tools, not committed), unless XD_REQUIRE_FILES=1
# exit: the test's own status; 77 skipped; 1 setup failure; 3 no marker (hang, boot failure).
set -uo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
initramfs="$1"; test_name="$2"; shift 2
args="$(IFS=,; echo "$*")"
kernel_dir="${XD_KERNEL_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/xdiffuser/kernel}"
log_dir="${XD_HIL_LOG_DIR:-$PWD}"
timeout_s="${XD_VM_TIMEOUT_S:-240}"

skip() {
  if [ "${XD_REQUIRE_VCAN:-0}" = "1" ]; then
    echo "vcan: FAIL (XD_REQUIRE_VCAN=1): $1"
    exit 1
  fi
  echo "vcan: SKIP: $1"
  exit 77
}

qemu="${XD_QEMU:-qemu-system-x86_64}"
command -v "$qemu" >/dev/null || skip "$qemu not installed (tools/setup.sh)"
if [ ! -s "$kernel_dir/vmlinux" ] || [ ! -s "$kernel_dir/modules/vcan.ko" ]; then
  if [ "${XD_REQUIRE_VCAN:-0}" = "1" ]; then
    XD_KERNEL_DIR="$kernel_dir" "$here/fetch_kernel.sh" || skip "fetch_kernel.sh failed"
  else
    skip "no kernel in $kernel_dir (run tests/hal/vcan/fetch_kernel.sh)"
  fi
fi
[ -s "$initramfs" ] || { echo "vcan: no initramfs $initramfs"; exit 1; }
if [ -n "${XD_VCAN_FILES:-}" ]; then
  IFS=: read -r -a data_files <<< "$XD_VCAN_FILES"
  for f in "${data_files[@]}"; do
    if [ ! -s "$f" ]; then
      [ "${XD_REQUIRE_FILES:-0}" = "1" ] && { echo "vcan: FAIL (XD_REQUIRE_FILES=1): missing $f"; exit 1; }
      echo "vcan: SKIP: $f is missing (build it: see docs/hil.md)"
      exit 77
    fi
  done
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# Append the modules as a second cpio archive: the kernel unpacks concatenated archives in order.
mkdir -p "$work/m/lib/modules"
cp "$kernel_dir"/modules/*.ko "$work/m/lib/modules/"
if [ -n "${XD_VCAN_FILES:-}" ]; then
  mkdir -p "$work/m/data"
  for f in "${data_files[@]}"; do cp "$f" "$work/m/data/"; done
fi
(cd "$work/m" && find . | LC_ALL=C sort | cpio -o -H newc --quiet) > "$work/modules.cpio"
cat "$initramfs" "$work/modules.cpio" > "$work/initrd.cpio"

accel=tcg
# KVM only with real hardware virtualisation; PVM-backed /dev/kvm hangs a stock kernel.
if [ -w /dev/kvm ] && grep -qE '\b(vmx|svm)\b' /proc/cpuinfo && [ "${XD_VM_KVM:-0}" = "1" ]; then accel=kvm; fi

mkdir -p "$log_dir"
log_name="${XD_HIL_LOG_NAME:-$test_name}"
console="$log_dir/$log_name.console.log"
start_ns=$(date +%s%N)
timeout "$timeout_s" "$qemu" -M pc -nodefaults -accel "$accel" -m "${XD_VM_MEMORY:-512M}" -smp 1 \
  -display none -no-reboot -serial "file:$console" \
  -kernel "$kernel_dir/vmlinux" -initrd "$work/initrd.cpio" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 XD_TEST=$test_name XD_ARGS=$args" \
  </dev/null >"$work/qemu.out" 2>&1
qemu_rc=$?
end_ns=$(date +%s%N)
elapsed_ms=$(( (end_ns - start_ns) / 1000000 ))

# The test's own output, without the candump log and kernel noise.
sed -e '/^XD_CANDUMP_BEGIN/,/^XD_CANDUMP_END/d' "$console" | tr -d '\r'
sed -n '/^XD_CANDUMP_BEGIN/,/^XD_CANDUMP_END/p' "$console" | tr -d '\r' | sed '1d;$d' \
  > "$log_dir/$log_name.candump.log"
echo "vcan: VM boot + test + poweroff: ${elapsed_ms} ms (accel $accel)," \
     "$(wc -l < "$log_dir/$log_name.candump.log") frames in $log_dir/$log_name.candump.log"

marker="$(tr -d '\r' < "$console" | sed -n 's/^XD_VCAN_EXIT=\([0-9]*\)$/\1/p' | tail -n1)"
if [ -z "$marker" ]; then
  echo "vcan: FAIL: no exit marker (qemu exit $qemu_rc; VM hang, boot failure or timeout ${timeout_s}s)"
  cat "$work/qemu.out"
  exit 3
fi
exit "$marker"
