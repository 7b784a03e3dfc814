#!/usr/bin/env bash
# ctest intel.accuracy_suites: the accuracy-bearing suites once more on Intel's OpenCL CPU
# runtime (scripts/install-intel-opencl.sh), in one process: closed-form cases, the stress
# suite and its bounds, light types, colour passes, culling identities, degenerate input,
# the double reference, and bad input through the tool (not the tool's run of the whole
# stress table: the same cases, asserted here case by case). Skipped (77) where the runtime is
# not installed, unless PHONGCL_REQUIRE_INTEL=1 (scripts/intel-opencl-test.sh) makes that
# a failure.
set -euo pipefail
tool=$1 tests=$2
if ! "$tool" info | grep -q '(intel:0)'; then
  echo "SKIPPED: no Intel OpenCL platform ('phongcl info' lists none); scripts/install-intel-opencl.sh installs it, scripts/intel-opencl-test.sh runs these tests there"
  [[ ${PHONGCL_REQUIRE_INTEL:-0} == 1 ]] && exit 1
  exit 77
fi
PHONGCL_DEVICE=intel:0 exec "$tests" \
  --gtest_filter='*ClosedForm*:*Stress*:*LightTypes*:*Culling*:*BadInput*:*AgainstReference*:*Degenerate*:-Stress.TheToolPrintsEveryCaseInBothModesAndExitsZero'
