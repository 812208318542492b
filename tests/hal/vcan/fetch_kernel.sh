#!/usr/bin/env bash
# Fetches Debian's generic amd64 kernel (which has CAN, unlike this host's kernel) into a cache
# directory for the QEMU vcan tests. It is downloaded with `apt-get download` and unpacked with
# `dpkg -x`: it is NEVER installed as the system kernel.
#
# Output, in $XD_KERNEL_DIR (default ${XDG_CACHE_HOME:-$HOME/.cache}/xdiffuser/kernel):
#   vmlinux            the uncompressed kernel (boots ~2.5 s faster than bzImage under TCG)
#   modules/*.ko       can-dev, can, can-raw, can-bcm, can-gw, vcan
#   VERSION            the kernel release, e.g. 6.1.0-58-amd64
# Idempotent: returns at once when VERSION and the files are present.
set -euo pipefail

dir="${XD_KERNEL_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/xdiffuser/kernel}"
mkdir -p "$dir"
if [ -s "$dir/VERSION" ] && [ -s "$dir/vmlinux" ] && [ -s "$dir/modules/vcan.ko" ]; then
  echo "fetch_kernel: $(cat "$dir/VERSION") already in $dir"
  exit 0
fi

# linux-image-amd64 is the meta package; its dependency names the current ABI (6.1.0-NN-amd64).
pkg="$(apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9][^ ]*-amd64\)$/\1/p' | head -n1)"
if [ -z "$pkg" ]; then
  echo "fetch_kernel: cannot resolve linux-image-amd64 (run apt-get update?)" >&2
  exit 1
fi
release="${pkg#linux-image-}"
echo "fetch_kernel: $pkg"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
(cd "$work" && apt-get download -q "$pkg" >/dev/null)
deb="$(ls "$work"/*.deb | head -n1)"
dpkg -x "$deb" "$work/root"

# vmlinux: the bzImage carries an xz stream; find its magic and unpack from there.
bz="$work/root/boot/vmlinuz-$release"
offset="$(LC_ALL=C grep -obUaP '\xfd7zXZ\x00' "$bz" | head -n1 | cut -d: -f1)"
if [ -z "$offset" ]; then
  echo "fetch_kernel: no xz payload in $bz" >&2
  exit 1
fi
tail -c +"$((offset + 1))" "$bz" | xz -dc 2>/dev/null > "$work/vmlinux" || true
if ! head -c 4 "$work/vmlinux" | grep -q $'\x7fELF'; then
  echo "fetch_kernel: the xz payload is not an ELF kernel" >&2
  exit 1
fi

mkdir -p "$dir/modules"
moddir="$work/root/lib/modules/$release/kernel"
for m in drivers/net/can/dev/can-dev net/can/can net/can/can-raw net/can/can-bcm net/can/can-gw \
         drivers/net/can/vcan; do
  src="$moddir/$m.ko"
  [ -f "$src" ] || src="$(ls "$moddir/$m".ko* 2>/dev/null | head -n1)"
  if [ -z "$src" ] || [ ! -f "$src" ]; then
    echo "fetch_kernel: missing module $m" >&2
    exit 1
  fi
  case "$src" in
    *.ko.xz) xz -dc "$src" > "$dir/modules/$(basename "$m").ko" ;;
    *) cp "$src" "$dir/modules/$(basename "$m").ko" ;;
  esac
done
mv "$work/vmlinux" "$dir/vmlinux"
echo "$release" > "$dir/VERSION"
echo "fetch_kernel: $release ready in $dir"
