#!/usr/bin/env bash
# Installs everything xdiffuser needs from Debian 12 packages. Run as root.
# Idempotent: when every package is already installed it returns in well under a second.
# The package list and the pitfalls of each package are documented in docs/platform.md.
set -euo pipefail

packages=(
  # toolchain and build
  build-essential cmake ninja-build pkg-config git ca-certificates
  clang libclang-rt-14-dev            # libFuzzer targets and the clang presets
  clang-format clang-tidy             # tools/check_style.sh (format on changed lines, tidy)
  # no-heap core and geometry
  libeigen3-dev libnanoflann-dev
  # simulation: Box2D mazes, libccd collisions, CGAL mesh geometry
  libbox2d-dev libccd-dev libcgal-dev zlib1g-dev
  # inspection tours: the CBC MILP reference (pkg-config cbc osi-clp)
  coinor-libcbc-dev
  # the Boost Graph Library Dijkstra baseline of `xdtool bench --pack` (header-only; CGAL needs it too)
  libboost-dev
  # training on CPU: LibTorch with a threaded OpenBLAS (reference BLAS is ~15x slower)
  libtorch-dev libopenblas0-pthread
  # data-parallel training: Gloo's headers for LibTorch's c10d ProcessGroupGloo
  libgloo-dev
  # the car's map-aware expert: Reeds-Shepp planning (host side only)
  libompl-dev
  # occupancy-grid maps as PNG
  libpng-dev
  # host file formats and command lines: JSON, npz (ZIP), CLI11 (docs/platform.md)
  nlohmann-json3-dev libzip-dev libcli11-dev
  # user maps: ROS map_server YAML (libyaml; the PNG images need libpng-dev above), docs/maps.md
  libyaml-dev
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # pictures (SVG -> PNG) and dataset cross-checks with NumPy
  librsvg2-bin python3 python3-numpy
  # a real vcan bus for hardware-in-loop tests: Debian's generic kernel in a QEMU micro-VM
  qemu-system-x86 busybox-static can-utils cpio xz-utils kmod
  # the Cortex-M7 firmware (arm-none-eabi-gcc, newlib-nano, C++ headers) under QEMU mps2-an500;
  # callgrind for the x86 instruction-count bounds
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm valgrind
)
# The MAVLink wire check against node-mavlink (tests/hal/mavlink_interop: the test installs its
# npm packages into the build tree) needs node and npm. Debian's nodejs 18 and npm do; a machine
# with a node of its own (e.g. one whose nodejs package bundles npm) is left as it is.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "setup: missing packages (${missing[*]}) and not root: run as root" >&2
  exit 1
fi

echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
