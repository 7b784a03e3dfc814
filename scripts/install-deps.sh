#!/usr/bin/env bash
# Installs the Debian 12 packages phongcl needs, skipping those already installed.
set -euo pipefail
packages=(
  build-essential cmake pkg-config git        # toolchain
  pocl-opencl-icd ocl-icd-opencl-dev           # OpenCL on the CPU (PoCL) and the ICD loader
  opencl-c-headers opencl-clhpp-headers        # CL/cl.h and CL/opencl.hpp
  libopenimageio-dev                           # OpenEXR/PNG/JPEG via OpenImageIO
  nlohmann-json3-dev libcli11-dev              # scene JSON, command line
  libsimdjson-dev                              # reading scene JSON at the speed of the disk
  googletest libgtest-dev libbenchmark-dev     # tests and benchmarks
  libhalide14-0-dev                            # the Halide peer in the benchmarks
  python3-matplotlib                           # the benchmark's time-against-error plot
  python3-dev pybind11-dev                     # the Python module phongcl
  python3-numpy python3-pytest                 # its arrays and its tests
  clang-14 libclang-rt-14-dev oclgrind         # fuzzing (libFuzzer), kernel checking
  debootstrap                                  # CI's fresh-machine stage
  openmpi-bin libopenmpi-dev                   # several machines: mpirun -n N phongcl render
  iproute2                                     # ctest mpi.two_hosts: hosts as network namespaces
)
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
