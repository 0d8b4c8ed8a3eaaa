#!/usr/bin/env bash
# Installs everything clothmix needs on Debian 12: the build tools and libraries (Debian packages
# only), the third-party clients the interop tests drive (Blender, Chromium), and the viewer's
# npm packages from their lockfiles. Safe to run again. Uses sudo when not run as root.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

packages=(
  # build
  build-essential cmake ninja-build pkg-config clang-format clang-tidy git
  # libraries
  libeigen3-dev libfmt-dev nlohmann-json3-dev libtoml11-dev libtinyobjloader-dev
  libtinygltf-dev libcli11-dev libcpp-httplib-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # interop and browser tests, benchmark peers
  nodejs blender chromium python3 python3-numpy python3-sklearn libopenblas0-pthread imagemagick
)

export DEBIAN_FRONTEND=noninteractive
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Some machines carry a Node.js build that bundles npm; Debian's npm is only needed without it.
command -v npm >/dev/null 2>&1 || missing+=(npm)
if [ "${#missing[@]}" -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm packages, exactly as locked.
for dir in viewer tests/interop; do
  if [ -f "$dir/package-lock.json" ]; then
    echo "install-deps: npm ci in $dir"
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
  fi
done
echo "install-deps: done"
