#!/usr/bin/env bash
# Fresh Debian 12, as root: install what is missing, build with warnings as errors, and
# run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --all
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPHONGCL_WERROR=ON -DPHONGCL_BUILD_TESTS=ON \
  -DPHONGCL_BUILD_BENCH=ON  # on: a missing package fails here, not as tests left out
cmake --build build -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)"
if [[ ! -e /etc/OpenCL/vendors/zz-phongcl-intel-opencl.icd ]]; then
  echo "intel.accuracy_suites skipped: Intel's OpenCL CPU runtime is not installed (scripts/intel-opencl-test.sh installs it and runs them)"
fi
