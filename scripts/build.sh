#!/usr/bin/env bash
# Installs the dependencies (if missing), configures and builds popengine into build/ (or $POPENGINE_BUILD_DIR).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${POPENGINE_BUILD_DIR:-$root/build}
"$root/scripts/install-deps.sh" mpi
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j"$(nproc)"
