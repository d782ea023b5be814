#!/usr/bin/env bash
# Builds the libFuzzer targets with clang into build-fuzz/ and fuzzes the BVH reader for N seconds (default 60):
#   scripts/fuzz.sh [seconds] [extra libFuzzer flags...]
# The corpus grows in build-fuzz/corpus/bvh (seeded with data/*.bvh and tests/data/*.bvh); a crashing input is
# saved under build-fuzz/crashes/ and the script exits non-zero.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-fuzz
seconds=${1:-60}
shift $(( $# > 0 ? 1 : 0 ))

"$root/scripts/install-deps.sh"
if ! command -v clang++-14 >/dev/null || ! ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
    if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
    $sudo apt-get install -y clang-14 libclang-rt-14-dev
fi

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DPOPENGINE_FUZZ=ON \
      -DPOPENGINE_BUILD_TESTS=OFF -DPOPENGINE_BUILD_BENCH=OFF -DPOPENGINE_NATIVE=OFF >/dev/null
cmake --build "$build" --target bvh_fuzz -j"$(nproc)"

corpus=$build/corpus/bvh
mkdir -p "$corpus" "$build/crashes"
cp "$root"/data/*.bvh "$root"/tests/data/*.bvh "$corpus"/
# -max_len: the bundled walk's HIERARCHY is 4 kB; longer inputs only add MOTION rows and slow every run.
"$build/fuzz/bvh_fuzz" "$corpus" -dict="$root/fuzz/bvh.dict" -max_len=8192 -max_total_time="$seconds" \
    -artifact_prefix="$build/crashes/" -print_final_stats=1 "$@"
