#!/usr/bin/env bash
# Installs walkscan's build and test dependencies from the Debian 12 package archive, and nothing else.
# Idempotent: when every package is present it prints so and changes nothing.
set -euo pipefail

PACKAGES=(
    cmake g++ make pkg-config git
    libopenvdb-dev libtbb-dev libblosc-dev libboost-iostreams-dev zlib1g-dev
    libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools
    glslang-tools glslang-dev spirv-tools
    libglfw3-dev libglm-dev libimgui-dev libeigen3-dev
    nlohmann-json3-dev libstb-dev fonts-dejavu-core
    libpugixml-dev # the XML section of E57 files
    libgtest-dev libgmock-dev
    libembree-dev
    libminizip-dev libxml2-dev # the audit's BCF archive (minizip) and the test that reads it back (libxml2)
    libpcl-dev python3-open3d # only for the baselines of tools/bench_model_compare
    xvfb xauth chromium
    clang libclang-rt-14-dev clang-format ccache # CI: the sanitizer and libFuzzer builds, the format check, build cache
    slurm-wlm munge # the Slurm test of walkscan batch --slurm (a one-node cluster on localhost)
)

missing=()
for p in "${PACKAGES[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if [ ${#missing[@]} -eq 0 ]; then
    echo "install-deps: all ${#PACKAGES[@]} packages present, nothing to do"
    exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
