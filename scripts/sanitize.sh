#!/usr/bin/env bash
# Builds everything with AddressSanitizer and UndefinedBehaviorSanitizer (gcc) in build-asan/
# and runs the whole test suite there. Any sanitizer report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --all
# detect_leaks=0: LeakSanitizer reports allocations that PoCL and its LLVM keep for the life
#   of the process (the compiler's global state, the ICD loader's platform list); they are
#   not ours and are never freed by design. Leaks of our own objects are covered by the
#   soak test (resident memory and live OpenCL objects over 1,000 shades).
# abort_on_error=1 (and halt_on_error=1 for UBSan): a report ends the test with a failure
#   rather than a message that a passing test would hide. print_stacktrace=1: say where.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPHONGCL_WERROR=ON \
  -DPHONGCL_SANITIZE=ON -DPHONGCL_BUILD_BENCH=OFF
cmake --build build-asan -j "$(nproc)"
# All tests but the install.* ones: their consumers are separate programs built
# without sanitizers against the instrumented library, which ASan refuses to start ("ASan
# runtime does not come first"); scripts/test.sh runs them. The soak test skips its resident
# memory bound here (ASan's quarantine keeps freed memory resident) and keeps the others.
ctest --test-dir build-asan --output-on-failure -j "$(nproc)" -E '^install\.'
