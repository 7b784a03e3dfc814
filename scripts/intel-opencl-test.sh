#!/usr/bin/env bash
# CI stage: Intel's OpenCL CPU runtime installed (scripts/install-intel-opencl.sh, pip's
# download cache making it quick), then the accuracy-bearing tests on its device (ctest
# intel.accuracy_suites, PHONGCL_DEVICE=intel:0), failing rather than skipping. A machine
# that did not have the runtime before this stage does not have it after, so the stages
# that follow see PoCL alone.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ ! -e /etc/OpenCL/vendors/zz-phongcl-intel-opencl.icd ]]; then
  trap 'scripts/install-intel-opencl.sh --uninstall' EXIT
fi
scripts/install-intel-opencl.sh
if [[ ! -f build/CMakeCache.txt ]]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPHONGCL_WERROR=ON
fi
cmake --build build -j "$(nproc)" --target phongcl_tool phongcl_tests
build/phongcl info
PHONGCL_REQUIRE_INTEL=1 ctest --test-dir build -R '^intel\.' --output-on-failure --timeout 540
