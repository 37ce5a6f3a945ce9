#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs every build, test and benchmark dependency of mocapkit from Debian 12
# packages (and the Khronos glTF-Validator from the npm registry). Idempotent:
# packages already present are left alone; re-running is cheap.
#   --fuzz  also clang and its libFuzzer runtime (for scripts/fuzz.sh)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libtinygltf-dev nlohmann-json3-dev libstb-dev
  libassimp-dev assimp-utils
  libopenexr-dev libimath-dev
  python3-imath  # Debian 12 ImathTargets.cmake references libPyImath; without it CMake warns
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libfast-float-dev libtbb-dev
  libhwy-dev  # Highway: the skinning kernels' one source for AVX-512, AVX2 and SSE4
  libnanoflann-dev  # KD-trees of registration and deformation transfer
  pybind11-dev python3-dev python3-numpy python3-pytest python3-venv  # the Python package and its tests
  zlib1g-dev  # the FBX writer's compressed arrays
  libcairo2-dev  # the PNGs of plot and preview
  slurmctld slurmd slurm-client munge  # tests/slurm: a one-node Slurm farm runs scripts/slurm-array.sh
  nodejs npm
  chromium  # the headless browser that opens mocap view's pages in the tests
)
if [ "${1:-}" = "--fuzz" ]; then packages+=(clang-14 libclang-rt-14-dev); fi

if ! command -v dpkg-query >/dev/null 2>&1 || ! command -v apt-get >/dev/null 2>&1; then
  echo "install-deps: error: needs a Debian system with apt-get (Debian 12 is what CI uses)" >&2
  exit 1
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# nodejs/npm may come from elsewhere on a developer machine: accept working binaries.
if command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1; then
  filtered=()
  for p in "${missing[@]}"; do [[ "$p" == nodejs || "$p" == npm ]] || filtered+=("$p"); done
  missing=("${filtered[@]}")
fi

if [ "${#missing[@]}" -gt 0 ]; then
  if [ -n "$SUDO" ] && ! command -v sudo >/dev/null 2>&1; then
    echo "install-deps: error: not root and sudo is missing; run as root: ${missing[*]}" >&2
    exit 1
  fi
  echo "install-deps: installing ${missing[*]}" >&2
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all Debian packages present" >&2
fi

# glTF-Validator and three.js (npm packages gltf-validator, three) into the project's tools
# folder: independent readers of the glTF files the tests write.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tools="$here/build-tools"
# puppeteer-core drives the Debian chromium (never `puppeteer`, which downloads a browser of its
# own); 24.x is the last line that runs on Debian's Node 20. pngjs decodes its screenshots.
for spec in gltf-validator@2.0.0-dev.3.10 three@0.160.0 puppeteer-core@24.43.1 pngjs@7.0.0; do
  name="${spec%@*}"
  if [ ! -f "$tools/node_modules/$name/package.json" ]; then
    mkdir -p "$tools"
    (cd "$tools" && [ -f package.json ] || echo '{"name":"mocapkit-tools","private":true}' > "$tools/package.json")
    if ! (cd "$tools" && npm install --no-audit --no-fund --silent "$spec" >&2); then
      echo "install-deps: warning: could not install $spec from npm; the tests that use it will fail" >&2
    fi
  fi
done
