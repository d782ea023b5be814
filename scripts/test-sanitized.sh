#!/usr/bin/env bash
# Every test suite again, built with AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/ (or
# $POPENGINE_ASAN_BUILD_DIR); .ci/run runs it after ./run-tests. The Vulkan suites run too, on lavapipe under
# validation; any ASan or UBSan report fails its test.
# Leak checking is off: lavapipe's allocations that live until exit are made by the driver library, which the
# Vulkan loader unloads at vkDestroyInstance, so LeakSanitizer sees "<unknown module>" stacks that no suppression
# scoped to Mesa can match, and an unscoped one would hide popengine's own leaks too.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${POPENGINE_ASAN_BUILD_DIR:-$root/build-asan}
# RelWithDebInfo: -O2 keeps the suites fast enough, -g gives reports file:line stacks. No benchmarks.
POPENGINE_BUILD_DIR=$build "$root/scripts/build.sh" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOPENGINE_SANITIZE=ON \
    -DPOPENGINE_BUILD_BENCH=OFF
export ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:strict_init_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd "$build"
ctest --output-on-failure -j"$(nproc)" --timeout 900
