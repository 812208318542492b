#!/usr/bin/env bash
# Builds the base initramfs (newc cpio) of the vcan test VM: busybox-static as /init's shell,
# init.sh, the given static test binaries, and can-utils (candump, cansend, with the shared
# libraries ldd lists). The kernel modules are appended at run time by run_vcan_test.sh, so this
# archive does not depend on which kernel is in the cache.
# usage: build_initramfs.sh OUT.cpio INIT.sh BINARY...
set -euo pipefail
out="$1"; init="$2"; shift 2
stage="$(mktemp -d)"
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage"/{bin,dev,proc,sys,tmp,lib/modules}
busybox="$(command -v busybox)"
file -L "$busybox" | grep -q "statically linked" || { echo "busybox is not static (install busybox-static)" >&2; exit 1; }
cp "$busybox" "$stage/bin/busybox"
cp "$init" "$stage/init"
chmod +x "$stage/init"
copy_with_libs() {
  local exe="$1"
  cp "$exe" "$stage/bin/"
  ldd "$exe" | awk '/=>/ {print $3} /^\t\/lib/ {print $1}' | while read -r lib; do
    [ -n "$lib" ] && [ -f "$lib" ] || continue
    mkdir -p "$stage$(dirname "$lib")"
    cp -L "$lib" "$stage$lib"
  done
}
# Test binaries: static ones as they are, dynamic ones with their libraries.
for b in "$@"; do
  if file -L "$b" | grep -q "statically linked"; then cp "$b" "$stage/bin/"; else copy_with_libs "$b"; fi
done
for tool in candump cansend; do
  copy_with_libs "$(command -v $tool)"
done
# glibc's loader is found by its absolute path; /lib64 must exist for it.
if [ -d "$stage/lib64" ] || [ -f /lib64/ld-linux-x86-64.so.2 ]; then
  mkdir -p "$stage/lib64"
  cp -L /lib64/ld-linux-x86-64.so.2 "$stage/lib64/"
fi
(cd "$stage" && find . | LC_ALL=C sort | cpio -o -H newc --quiet) > "$out.tmp"
mv "$out.tmp" "$out"
