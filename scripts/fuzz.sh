#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz) with clang, ASan and UBSan in build-fuzz/, and runs
# each from the seed corpus in tests/fuzz/corpus/. Fails on any crash, sanitizer report,
# timeout or out-of-memory; the input that caused it is left in build-fuzz/artifacts/ (add it
# to the tests as a regression case).
#
# By default (CI) the run is reproducible: a fixed seed and a fixed number of inputs per target
# (FUZZ_SEED, FUZZ_RUNS_SCENE, FUZZ_RUNS_GBUFFER), so what passes here passes in CI; 120 s per
# target caps it on a slow machine. FUZZ_SECONDS=N instead explores for N seconds per target
# with a random seed: use that to look for new bugs, not to gate a commit.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --all
declare -A runs=([scene]="${FUZZ_RUNS_SCENE:-500000}" [gbuffer]="${FUZZ_RUNS_GBUFFER:-50000}")
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
  -DPHONGCL_FUZZ=ON -DPHONGCL_BUILD_BENCH=OFF  # -Werror is the gcc build's (scripts/test.sh)
cmake --build build-fuzz -j "$(nproc)" --target fuzz_scene fuzz_gbuffer
# Leaks inside OpenImageIO's plugin registry are process-lifetime; see scripts/sanitize.sh.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
mkdir -p build-fuzz/artifacts
for target in scene gbuffer; do
  corpus="build-fuzz/corpus/$target"  # new inputs go here; the committed seeds stay as they are
  mkdir -p "$corpus"
  if [[ -n "${FUZZ_SECONDS:-}" ]]; then
    budget=(-max_total_time="$FUZZ_SECONDS")
  else
    budget=(-seed="${FUZZ_SEED:-1}" -runs="${runs[$target]}" -max_total_time=120)
  fi
  "build-fuzz/tests/fuzz/fuzz_$target" "${budget[@]}" -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="build-fuzz/artifacts/$target-" -print_final_stats=1 \
    "$corpus" "tests/fuzz/corpus/$target"
done
