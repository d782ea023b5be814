#!/usr/bin/env bash
# Regenerates every committed benchmark result under bench/results/: installs the optional peers, builds a
# Release tree in build-bench/, runs the kernel benchmarks (Google Benchmark, both backends in one run) and
# popengine_experiments (whole runs vs peers, bandwidth, the paper's Tables 2-4 and Figure 8). Takes about
# 25 minutes on a loaded 2-core machine. (The Q-learning benchmark, popengine_ql_bench, keeps its own results.)
#   scripts/bench.sh            the default sizes
#   scripts/bench.sh --large    the kernel sweep also at N = 10^7 and P = 10^4 x 10^3 (several GB of memory)
set -euo pipefail

cd "$(dirname "$0")/.."
large=()
for arg in "$@"; do
  case "$arg" in
    --large) large=(--large) ;;
    *) echo "scripts/bench.sh: unknown flag '$arg' (expected --large)" >&2; exit 2 ;;
  esac
done

scripts/install-deps.sh mpi bench
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build-bench -j"$(nproc)" --target popengine_bench popengine_experiments

results=bench/results
mkdir -p "$results"
build-bench/bench/popengine_bench "${large[@]}" --ratios_out="$results/kernels_ratios.md" \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_color=false \
  --benchmark_out="$results/kernels.json" --benchmark_out_format=json | tee "$results/kernels.txt"
build-bench/bench/popengine_experiments --out "$results" --repeats 3
echo "scripts/bench.sh: results in $results/"
