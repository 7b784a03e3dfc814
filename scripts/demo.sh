#!/usr/bin/env bash
# Fresh Debian 12, as root: install what the library, the tool and the demo need (the
# small set of scripts/install-deps.sh), build the tool, render the demo to demo.png.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target phongcl_tool
build/phongcl demo --out demo.png
