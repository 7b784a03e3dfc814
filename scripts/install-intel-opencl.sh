#!/usr/bin/env bash
# Optional: Intel's OpenCL CPU runtime beside PoCL (docs/building.md). As root:
#   scripts/install-intel-opencl.sh              install (again: a no-op apart from checks)
#   scripts/install-intel-opencl.sh --uninstall  remove everything it installed (not the
#                                                downloads in /var/cache/phongcl-intel-opencl)
# PHONGCL_INTEL_OPENCL_PREFIX moves the install (default /opt/phongcl-intel-opencl).
#
# The runtime comes from PyPI at fixed versions into a virtual environment of its own, not
# the system Python. Outside that folder it changes two files:
#   /etc/OpenCL/vendors/zz-phongcl-intel-opencl.icd  the ICD file naming
#     PREFIX/lib/libintelocl.so (the wheel's own names a placeholder path); the ICD loader
#     orders platforms by their files' names, so "zz-" after pocl.icd keeps every device
#     index PoCL's devices had;
#   /etc/ld.so.conf.d/phongcl-intel-opencl.conf   PREFIX/tbb on the loader's path, so that
#     processes load the wheel's oneTBB rather than Debian's older one: phongcl loads
#     Debian's libtbb.so.12 through OpenImageIO before the ICD loader opens the runtime, and
#     the runtime refuses a TBB older than its own ("TBB version doesn't match"), leaving its
#     platform out. The runtime finds its other libraries itself (RUNPATH $ORIGIN).
set -euo pipefail

prefix=${PHONGCL_INTEL_OPENCL_PREFIX:-/opt/phongcl-intel-opencl}
icd_file=/etc/OpenCL/vendors/zz-phongcl-intel-opencl.icd
ld_conf=/etc/ld.so.conf.d/phongcl-intel-opencl.conf
wheels=/var/cache/phongcl-intel-opencl  # downloads, kept by --uninstall
marker="$prefix/phongcl-intel-opencl"  # names the folder as ours before --uninstall deletes it
# Pinned: the runtime, the compiler runtime libintelocl.so needs (libimf, libsvml, libirng,
# libintlc) but does not declare, and what pip brings with them.
packages=(intel-opencl-rt==2026.2.0 intel-cmplr-lib-rt==2026.2.0 intel-cmplr-lic-rt==2026.2.0
  tbb==2023.2.0 tcmlib==1.6.0)
tbb_libraries=(libtbb.so.12 libtbbmalloc.so.2 libtbbbind.so.3 libtbbbind_2_0.so.3
  libtbbbind_2_5.so.3)

if [[ $(id -u) -ne 0 ]]; then
  echo "install-intel-opencl.sh: run as root (it writes $icd_file and $ld_conf)" >&2
  exit 1
fi

if [[ ${1:-} == --uninstall ]]; then
  rm -f "$icd_file" "$ld_conf"
  ldconfig
  if [[ -e $marker ]]; then
    rm -rf "$prefix"
  elif [[ -e $prefix ]]; then
    echo "install-intel-opencl.sh: $prefix was not made by this script; left as it is" >&2
  fi
  echo "Intel OpenCL CPU runtime removed ($icd_file, $ld_conf, $prefix; downloads kept in $wheels)"
  exit 0
elif [[ $# -gt 0 ]]; then
  echo "usage: $0 [--uninstall]" >&2
  exit 1
fi

if ! /usr/bin/python3 -m venv --help > /dev/null 2>&1 || ! /usr/bin/python3 -c 'import ensurepip' 2> /dev/null; then
  apt-get install -y --no-install-recommends python3-venv  # Debian's venv needs ensurepip
fi
if [[ -e $prefix && ! -e $marker ]]; then
  echo "install-intel-opencl.sh: $prefix exists and was not made by this script" >&2
  exit 1
fi
if [[ ! -x $prefix/bin/pip ]]; then
  # The marker first: an install stopped half-way is still ours to finish or remove.
  mkdir -p "$prefix"
  touch "$marker"
  /usr/bin/python3 -m venv "$prefix"
fi
# The wheels are kept in a download folder of this script's (pip's own cache keeps
# nothing where the index says not to), so that a reinstall reads no network.
if ! "$prefix/bin/pip" install --quiet --no-index --find-links "$wheels" "${packages[@]}" 2> /dev/null; then
  "$prefix/bin/pip" download --quiet --dest "$wheels" "${packages[@]}"
  "$prefix/bin/pip" install --quiet --no-index --find-links "$wheels" "${packages[@]}"
fi

runtime="$prefix/lib/libintelocl.so"
[[ -f $runtime ]] || { echo "install-intel-opencl.sh: $runtime missing after pip install" >&2; exit 1; }
mkdir -p "$prefix/tbb"
for library in "${tbb_libraries[@]}"; do
  ln -sfn "../lib/$library" "$prefix/tbb/$library"
done
mkdir -p /etc/OpenCL/vendors
echo "$runtime" > "$icd_file"
# Named so that it sorts before x86_64-linux-gnu.conf: the first folder wins a soname.
echo "$prefix/tbb" > "$ld_conf"
ldconfig
first_tbb=$(ldconfig -p | grep -m1 'libtbb\.so\.12 ' || true)
if [[ $first_tbb != *"=> $prefix/tbb/libtbb.so.12" ]]; then
  echo "install-intel-opencl.sh: the loader picks another libtbb.so.12 first: $first_tbb" >&2
  exit 1
fi
echo "Intel OpenCL CPU runtime installed: $icd_file -> $runtime"
