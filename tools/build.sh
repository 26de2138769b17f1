#!/usr/bin/env bash
# Installs the dependencies (Debian 12 packages), configures and builds walkscan into build/.
# WALKSCAN_WERROR=ON turns compiler warnings into errors (CI sets it); WALKSCAN_CMAKE_ARGS adds CMake arguments.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
# ccache, where installed, keeps compiled objects between clones (paths taken relative to the clone's root).
LAUNCHER=()
if command -v ccache >/dev/null; then
    export CCACHE_BASEDIR="$PWD"
    LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
# shellcheck disable=SC2086 # WALKSCAN_CMAKE_ARGS is a list of arguments
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DWALKSCAN_WERROR="${WALKSCAN_WERROR:-OFF}" "${LAUNCHER[@]}" \
    ${WALKSCAN_CMAKE_ARGS:-}
cmake --build build -j "$(nproc)"
