#!/usr/bin/env bash
# Regenerates the committed benchmark results under bench/results/: installs the optional peers, builds a
# Release tree in build-bench/ and runs
#   popengine_bench        the kernel benchmarks (Google Benchmark, both backends in one run)
#   popengine_experiments  whole runs vs peers, bandwidth, the paper's Tables 2-4 and Figure 8
#   popengine_throughput   the generation loop vs the fast plain C++ loop, the naive one, NumPy (and PyTorch where
#                          installed), and the triad: bench/results/throughput.md, ~10 minutes on its own
# Everything takes about 35 minutes on a loaded 2-core machine. (The Q-learning benchmark, popengine_ql_bench,
# keeps its own results.)
#   scripts/bench.sh               everything, the default sizes
#   scripts/bench.sh --large       the kernel sweep also at N = 10^7 and P = 10^4 x 10^3 (several GB of memory)
#   scripts/bench.sh --throughput  bench/results/throughput.md only
set -euo pipefail

cd "$(dirname "$0")/.."
large=()
only_throughput=0
for arg in "$@"; do
  case "$arg" in
    --large) large=(--large) ;;
    --throughput) only_throughput=1 ;;
    *) echo "scripts/bench.sh: unknown flag '$arg' (expected --large or --throughput)" >&2; exit 2 ;;
  esac
done

scripts/install-deps.sh mpi bench
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build-bench -j"$(nproc)" --target popengine_bench popengine_experiments popengine_throughput

results=bench/results
mkdir -p "$results"
if [ "$only_throughput" = 0 ]; then
  build-bench/bench/popengine_bench "${large[@]}" --ratios_out="$results/kernels_ratios.md" \
    --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_color=false \
    --benchmark_out="$results/kernels.json" --benchmark_out_format=json | tee "$results/kernels.txt"
  build-bench/bench/popengine_experiments --out "$results" --repeats 3
fi
# Written beside, then moved: an interrupted run leaves the committed table as it was.
build-bench/bench/popengine_throughput --repeats 3 --python /usr/bin/python3 | tee "$results/throughput.md.new"
mv "$results/throughput.md.new" "$results/throughput.md"
echo "scripts/bench.sh: results in $results/"
