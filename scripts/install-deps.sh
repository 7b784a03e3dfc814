#!/usr/bin/env bash
# Installs the Debian 12 packages phongcl needs, skipping those already installed.
#   scripts/install-deps.sh         the library, the tool and the demo (scripts/demo.sh)
#   scripts/install-deps.sh --all   also the tests, benchmarks and CI (scripts/test.sh)
set -euo pipefail
packages=(
  build-essential cmake pkg-config             # toolchain
  pocl-opencl-icd ocl-icd-opencl-dev           # OpenCL on the CPU (PoCL) and the ICD loader
  opencl-c-headers opencl-clhpp-headers        # CL/cl.h and CL/opencl.hpp
  libopenimageio-dev                           # OpenEXR/PNG/JPEG via OpenImageIO
  nlohmann-json3-dev libcli11-dev              # scene JSON, command line
  libsimdjson-dev                              # reading scene JSON at the speed of the disk
)
all_packages=(
  git                                          # CI clones the repository
  googletest libgtest-dev libbenchmark-dev     # tests and benchmarks
  libhalide14-0-dev                            # the Halide peer in the benchmarks
  python3-matplotlib                           # time against error: phongcl bench --plot
  python3-dev pybind11-dev                     # the Python module phongcl
  python3-numpy python3-pytest                 # its arrays and its tests
  clang-14 libclang-rt-14-dev oclgrind         # fuzzing (libFuzzer), kernel checking
  debootstrap                                  # CI's fresh-machine stage
  openmpi-bin libopenmpi-dev                   # several machines: mpirun -n N phongcl render
  iproute2                                     # ctest mpi.two_hosts: hosts as network namespaces
)
case "${1:-}" in
  "") ;;
  --all) packages+=("${all_packages[@]}") ;;
  *) echo "install-deps.sh: unknown argument '$1' (expected nothing or --all)" >&2; exit 1 ;;
esac
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
