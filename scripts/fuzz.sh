#!/usr/bin/env bash
# Builds the libFuzzer targets with clang into build-fuzz/ and fuzzes one of them for N seconds (default 60):
#   scripts/fuzz.sh [bvh|flags] [seconds] [extra libFuzzer flags...]
#   bvh    the BVH reader (the default)
#   flags  the command line of popengine ga and popengine ql (flag tables and config builders)
# The corpus grows in build-fuzz/corpus/<target> (seeded with data/*.bvh and tests/data/*.bvh, or with typical
# command lines); a crashing input is saved under build-fuzz/crashes/ and the script exits non-zero.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-fuzz
target=bvh
if [ $# -gt 0 ] && { [ "$1" = bvh ] || [ "$1" = flags ]; }; then
    target=$1
    shift
fi
seconds=${1:-60}
shift $(( $# > 0 ? 1 : 0 ))

"$root/scripts/install-deps.sh"
if ! command -v clang++-14 >/dev/null || ! ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
    if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
    $sudo apt-get install -y clang-14 libclang-rt-14-dev
fi

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DPOPENGINE_FUZZ=ON \
      -DPOPENGINE_BUILD_TESTS=OFF -DPOPENGINE_BUILD_BENCH=OFF -DPOPENGINE_NATIVE=OFF >/dev/null
cmake --build "$build" --target "${target}_fuzz" -j"$(nproc)"

corpus=$build/corpus/$target
mkdir -p "$corpus" "$build/crashes"
if [ "$target" = bvh ]; then
    cp "$root"/data/*.bvh "$root"/tests/data/*.bvh "$corpus"/
    # -max_len: the bundled walk's HIERARCHY is 4 kB; longer inputs only add MOTION rows and slow every run.
    "$build/fuzz/bvh_fuzz" "$corpus" -dict="$root/fuzz/bvh.dict" -max_len=8192 -max_total_time="$seconds" \
        -artifact_prefix="$build/crashes/" -print_final_stats=1 "$@"
else
    # The first byte picks the command (even: ga, odd: ql), the rest are whitespace-separated words.
    printf '\0--population 24 --keep 0.5 --pairing all --mating blend,uniform --blend-rate 0.3 --mi 5 --seed 7' >"$corpus/ga"
    printf '\0--layout whole --cost rmse --tournament-size 3 --frames 10 --cycle-start 60 --cycle-end 120' >"$corpus/ga2"
    printf '\1--characters 4 --iterations 2 --steps 3 --alpha 0.5 --gamma 0.9 --lambda 0.8 --synthetic' >"$corpus/ql"
    printf '\1--epsilon-first 0.2 --epsilon-last=0 --rotation-actions 7 --backend cpu --device 0' >"$corpus/ql2"
    "$build/fuzz/flags_fuzz" "$corpus" -max_len=512 -max_total_time="$seconds" \
        -artifact_prefix="$build/crashes/flags-" -print_final_stats=1 "$@"
fi
