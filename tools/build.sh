#!/usr/bin/env bash
# Installs the dependencies (Debian 12 packages), configures and builds walkscan into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
