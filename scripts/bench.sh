#!/usr/bin/env bash
# Builds (Release) if needed, runs the whole-shade table against Halide and the Google Benchmark sweep,
# writes their JSON under bench/results/ and draws bench/results/time_vs_error.png.
# Extra arguments go to the sweep, e.g. --benchmark_filter=fast.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${PHONGCL_BENCH_BUILD:-build-bench}
results=bench/results
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)" --target phongcl_bench phongcl_ratios
mkdir -p "$results"
"$build"/bench/phongcl_ratios --out "$results/ratios.json"
"$build"/bench/phongcl_bench --benchmark_out="$results/sweep.json" \
  --benchmark_out_format=json "$@"
# Debian's matplotlib (python3-matplotlib), whatever python3 comes first in PATH.
/usr/bin/python3 bench/plot.py --sweep "$results/sweep.json" --ratios "$results/ratios.json" \
  --out "$results/time_vs_error.png"
echo "wrote $results/ratios.json, $results/sweep.json and $results/time_vs_error.png"
