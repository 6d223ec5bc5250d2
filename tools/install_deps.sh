#!/usr/bin/env bash
# Installs every Debian bookworm package that building, testing and benchmarking orbitrace need.
# With --bench, also what bench/ needs (Blender for Cycles, perf). Idempotent: packages already present are not reinstalled and apt is not updated when nothing is
# missing. Run as root (CI and the dev machines are root; elsewhere it uses sudo when available).
set -euo pipefail

packages=(
    build-essential cmake ninja-build pkg-config git
    libglm-dev            # quaternions, glm::slerp (camera math)
    libtinygltf-dev       # glTF 2.0 loading (scene module)
    libdraco-dev libmeshoptimizer-dev  # KHR_draco_mesh_compression, EXT_meshopt_compression (scene module)
    libembree-dev         # BVH build and traversal (accel module)
    libopenimageio-dev openimageio-tools  # image I/O, diffs, idiff/oiiotool
    libopenexr-dev libimath-dev           # EXR files (imageio module)
    openexr               # exrheader: inspect what lands in EXR headers (README, "EXR frame layout")
    libtbb-dev            # parallel tiles
    nlohmann-json3-dev    # camera-path and manifest JSON
    libcli11-dev          # command line
    libgtest-dev libgmock-dev  # tests
    libbenchmark-dev      # benchmarks
    python3 python3-numpy python3-openimageio  # image-checking scripts
    slurm-wlm munge       # farm test: a throwaway single-node Slurm cluster (tests/farm/slurm_test.sh)
    parallel              # GNU parallel: the farm recipe without a scheduler (docs/farms.md)
    chromium              # the golden HTML report is loaded and screenshotted headless (tests/cli/golden_report_test.cpp)
)

# Benchmarks also compare against Blender Cycles and profile with perf: `install_deps.sh --bench`.
if [ "${1:-}" = "--bench" ]; then
    packages+=(blender bc linux-perf valgrind)
fi

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if [ ${#missing[@]} -eq 0 ]; then
    echo "install_deps: all ${#packages[@]} packages present"
    exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "install_deps: run as root to install: ${missing[*]}" >&2; exit 1; }
    sudo=sudo
fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
