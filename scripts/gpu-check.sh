#!/usr/bin/env bash
# The prepared check for a machine with a GPU (issue 16), a few minutes end to end: prints the Vulkan devices and
# driver, runs the test suite on the device the Vulkan backend picks (the best: discrete > integrated > virtual >
# CPU) and prints how far the backends agree, op by op (the largest difference in ULP of each op and shape the
# tests compare, against its bound: tests/test_support.hpp's one rule, bit for bit on llvmpipe), then the
# throughput benchmark (breed at N = 10^5 and 10^6, the paper's runs) and the QL benchmark at 10^4
# characters, and writes bench/results/gpu-<device>.md naming the device, with the bandwidth the fused breed
# reaches (and its fraction of the device's peak where --peak-gbs is given).
#   scripts/gpu-check.sh [--build-dir DIR] [--peak-gbs GBS] [--quick]
#     --build-dir DIR  a Release build tree (default build-gpu); missing targets are built there
#     --peak-gbs GBS   the device's memory bandwidth from its data sheet, in GB/s
#     --quick          a dry run that fits lavapipe: the Vulkan tests only, throughput at N <= 10^4 once, QL at
#                      100 characters (10^4 characters take ~4 minutes on lavapipe)
# No test needs a GPU: on lavapipe the same script runs as a dry run (the results then name llvmpipe).
set -euo pipefail

cd "$(dirname "$0")/.."
build=build-gpu
peak_gbs=""
quick=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build="${2:?--build-dir needs a folder}"; shift 2 ;;
    --peak-gbs) peak_gbs="${2:?--peak-gbs needs a number}"; shift 2 ;;
    --quick) quick=1; shift ;;
    *) echo "scripts/gpu-check.sh: unknown flag '$1' (expected --build-dir DIR, --peak-gbs GBS or --quick)" >&2; exit 2 ;;
  esac
done
started=$(date +%s)

targets=(popengine popengine_tests popengine_throughput popengine_ql_bench)
if [[ ! -x "$build/popengine" || ! -x "$build/bench/popengine_throughput" || ! -x "$build/bench/popengine_ql_bench" ]]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" -j"$(nproc)" --target "${targets[@]}"
fi

echo "== Vulkan devices"
"$build/popengine" devices
if command -v vulkaninfo >/dev/null; then vulkaninfo --summary 2>/dev/null | sed -n '/^Devices:/,$p' || true; fi

# The device the Vulkan backend picks, by the same ranking as host/vulkan/context.cpp.
device=$("$build/popengine" devices | awk '
  /^\[[0-9]+\] / { name = substr($0, index($0, "] ") + 2) }
  /^ +type / { rank = /discrete/ ? 4 : /integrated/ ? 3 : /virtual/ ? 2 : 1
               if (rank > best) { best = rank; picked = name } }
  END { print picked }')
[[ -n "$device" ]] || { echo "scripts/gpu-check.sh: no Vulkan device listed" >&2; exit 1; }
slug=$(echo "$device" | tr 'A-Z' 'a-z' | sed -E 's/[^a-z0-9]+/-/g; s/^-+|-+$//g')
out="bench/results/gpu-$slug.md"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "== device: $device -> $out"

echo "== tests"
tests_filter=()
[[ $quick == 1 ]] && tests_filter=(-R 'Conformance|Staging|Spirv|PipelineCache|Backend|Validation|Fault')
tests_status=passed
: >"$work/agreement.tsv"
POPENGINE_AGREEMENT_LOG="$work/agreement.tsv" ctest --test-dir "$build" -j"$(nproc)" --output-on-failure \
  "${tests_filter[@]}" >"$work/ctest.txt" 2>&1 || tests_status=FAILED
tail -n 3 "$work/ctest.txt"

echo "== backends agree: the largest difference in ULP of each op and shape compared (bound: 0 on llvmpipe)"
# One line per comparison (op, shape, largest ULP, bound): the largest per op and shape, ops in name order.
agreement=$(awk -F'\t' '
  { key = $1 " | " $2; if (!(key in ulp) || $3 + 0 > ulp[key]) ulp[key] = $3 + 0; bound[key] = $4 }
  END { for (key in ulp) printf "| %s | %d | %s |\n", key, ulp[key], bound[key] }' "$work/agreement.tsv" | sort)
agreement_table=$(printf '| op | shape | largest ULP difference | bound |\n|---|---|---|---|\n%s\n' "$agreement")
echo "$agreement_table"
echo "$(echo "$agreement" | grep -c '^|') ops x shapes compared; largest difference $(echo "$agreement" \
  | awk -F'|' 'BEGIN { m = 0 } { if ($4 + 0 > m) m = $4 + 0 } END { print m }') ULP"

echo "== throughput"
throughput_flags=()
[[ $quick == 1 ]] && throughput_flags=(--quick --repeats 1)
"$build/bench/popengine_throughput" "${throughput_flags[@]}" | tee "$work/throughput.md"

echo "== QL"
ql_characters=10000
[[ $quick == 1 ]] && ql_characters=100
"$build/bench/popengine_ql_bench" --benchmark_filter="^ql/.*/B$ql_characters(/|\$)" --benchmark_color=false \
  | tee "$work/ql.txt"

# The fused breed reads two parents and writes the child: 3 x G x 4 bytes per evaluation (G = 150).
bandwidth=$(awk -F'|' -v peak="$peak_gbs" '
  function rate(text) { gsub(/ /, "", text); m = 1
    if (text ~ /G$/) m = 1e9; else if (text ~ /M$/) m = 1e6; else if (text ~ /k$/) m = 1e3
    sub(/[GMk]$/, "", text); return text * m }
  $2 ~ /whole/ && $4 ~ /popengine vulkan/ && $5 !~ /refused/ {
    gbs = rate($5) * 3 * 150 * 4 / 1e9
    n = $3; gsub(/ /, "", n)
    line = sprintf("| %s | %.1f GB/s | %s |", n, gbs, peak == "" ? "give --peak-gbs" : sprintf("%.1f%%", 100 * gbs / peak))
    print line }' "$work/throughput.md")

{
  echo "# GPU check: $device"
  echo
  echo "\`scripts/gpu-check.sh$([[ $quick == 1 ]] && echo ' --quick')\`, $(date -u +%Y-%m-%d), commit $(git rev-parse --short HEAD)." \
       "Host: $(lscpu | sed -n 's/^Model name: *//p' | head -1). Took $(( $(date +%s) - started )) s."
  echo
  echo '## Devices'
  echo
  echo '```'
  "$build/popengine" devices
  echo '```'
  echo
  echo "## Tests: $tests_status"
  echo
  echo '```'
  tail -n 3 "$work/ctest.txt"
  echo '```'
  echo
  echo '## Backends agree: the largest difference in ULP per op and shape'
  echo
  echo "$agreement_table"
  echo
  echo '## Fused breed: memory bandwidth reached (3 x 150 x 4 bytes per evaluation)'
  echo
  echo '| N | reached | of peak |'
  echo '|---|---|---|'
  echo "$bandwidth"
  echo
  sed 's/^# popengine throughput/## Throughput (popengine_throughput)/' "$work/throughput.md"
  echo
  echo "## QL at $ql_characters characters (popengine_ql_bench)"
  echo
  echo '```'
  grep -E '^(ql/|Benchmark|---)' "$work/ql.txt" || true
  echo '```'
} >"$out"
echo "== wrote $out in $(( $(date +%s) - started )) s; tests $tests_status"
[[ $tests_status == passed ]]
