#!/usr/bin/env bash
# Installs the dependencies (if missing), configures and builds popengine into build/ (or $POPENGINE_BUILD_DIR):
#   scripts/build.sh [cmake configure options...]
#   POPENGINE_TARGET=popengine   build that target alone (default: every target)
#   POPENGINE_QUIET=1            the build's output into <build>/build.log, its tail printed only if it fails
# The configure output goes to <build>/configure.log, printed only if configuring fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${POPENGINE_BUILD_DIR:-$root/build}
"$root/scripts/install-deps.sh" mpi
mkdir -p "$build"
if ! cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >"$build/configure.log" 2>&1; then
    cat "$build/configure.log" >&2
    echo "popengine: configuring failed (the log above: $build/configure.log)" >&2
    exit 1
fi
target=(${POPENGINE_TARGET:+--target "$POPENGINE_TARGET"})
if [ "${POPENGINE_QUIET:-0}" = 1 ]; then
    if ! cmake --build "$build" -j"$(nproc)" "${target[@]}" >"$build/build.log" 2>&1; then
        tail -n 40 "$build/build.log" >&2
        echo "popengine: the build failed (the whole log: $build/build.log)" >&2
        exit 1
    fi
else
    cmake --build "$build" -j"$(nproc)" "${target[@]}"
fi
