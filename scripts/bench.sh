#!/usr/bin/env bash
# Builds (Release) if needed, runs the whole-shade table against Halide and the Google Benchmark sweep,
# writes their JSON under bench/results/ and draws bench/results/time_vs_error.png.
# Extra arguments go to the sweep, e.g. --benchmark_filter=fast; PHONGCL_RATIOS_ARGS to the
# table, e.g. "--cases 512 --repeat 3" for a short run (the whole takes about 12 minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${PHONGCL_BENCH_BUILD:-build-bench}
results=bench/results
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)" --target phongcl_bench phongcl_ratios
mkdir -p "$results"
# shellcheck disable=SC2086  # words of their own
"$build"/bench/phongcl_ratios --out "$results/ratios.json" ${PHONGCL_RATIOS_ARGS:-}
"$build"/bench/phongcl_bench --benchmark_out="$results/sweep.json" \
  --benchmark_out_format=json "$@"
# Debian's matplotlib (python3-matplotlib), whatever python3 comes first in PATH.
/usr/bin/python3 bench/plot.py --sweep "$results/sweep.json" --ratios "$results/ratios.json" \
  --out "$results/time_vs_error.png"
echo "wrote $results/ratios.json, $results/sweep.json and $results/time_vs_error.png"
