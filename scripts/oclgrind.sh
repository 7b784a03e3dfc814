#!/usr/bin/env bash
# Runs every kernel variant (modes reference, precise, fast, each with and without AOVs) on
# tiny inputs (tests/shade_variants.cpp) under Oclgrind, with its memory checks (always on),
# data-race detection and API checks. Fails if Oclgrind reports anything or a run fails.
# Oclgrind replaces the OpenCL platform of the program it runs: the only device is the
# "Oclgrind Simulator", a CPU device with fp64, which the default device choice picks.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --all
build="${BUILD_DIR:-build}"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DPHONGCL_WERROR=ON
cmake --build "$build" -j "$(nproc)" --target phongcl_variants
failed=0
for variant in reference "reference aov" precise "precise aov" fast "fast aov"; do
  log="$build/oclgrind-${variant// /-}.log"
  # Oclgrind writes its reports to stderr; the program itself writes nothing there.
  # shellcheck disable=SC2086
  if oclgrind --data-races --check-api "$build/tests/phongcl_variants" $variant 2>"$log" &&
    [[ ! -s "$log" ]]; then
    echo "oclgrind $variant: no errors"
  else
    echo "oclgrind $variant: FAILED" >&2
    cat "$log" >&2
    failed=1
  fi
done
exit "$failed"
