#!/usr/bin/env bash
# Runs the README's two commands, exactly as written, each in a brand-new Debian 12 system:
# a `debootstrap --variant=minbase bookworm` chroot holding a clone of this repository's
# committed HEAD and nothing installed by hand. Fails when either command fails, so a
# package that the install step forgets fails CI here even where the CI machine has it.
#
#   scripts/fresh-machine-test.sh                 # both README commands, a fresh root each
#   scripts/fresh-machine-test.sh 'COMMAND' ...   # other commands, a fresh root each
#
# As root. The base system is built once and kept as a tarball in $PHONGCL_FRESH_CACHE
# (default /var/cache/phongcl-fresh-machine), with the .deb files apt downloads, so a rerun
# unpacks and installs but downloads nothing. Packages come from this machine's own Debian
# mirror; the chroot shares the host's network, nothing else. /proc, /sys and /dev are
# bind-mounted and unmounted on every exit path; the root is deleted only when nothing is
# mounted under it any more. KEEP=1 keeps the last root for a look.
set -euo pipefail
cd "$(dirname "$0")/.."
project=$(pwd)
cache=${PHONGCL_FRESH_CACHE:-/var/cache/phongcl-fresh-machine}
if (($#)); then commands=("$@"); else commands=('scripts/demo.sh && test -s demo.png' 'scripts/test.sh'); fi

step_start=$SECONDS
step() { echo "=== fresh machine: $*"; step_start=$SECONDS; }
step_done() { echo "=== fresh machine: $* took $((SECONDS - step_start)) s"; }

[ "$(id -u)" = 0 ] || { echo "fresh-machine-test: needs root (chroot, mount)" >&2; exit 2; }
[ -z "$(git status --porcelain --untracked-files=no)" ] ||
  echo "fresh-machine-test: note: uncommitted changes are not tested, only HEAD $(git rev-parse --short HEAD)"

mkdir -p "$cache/archives"
base=$cache/bookworm-minbase.tar
mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
mirror=${mirror:-http://deb.debian.org/debian}
if [ ! -s "$base" ]; then
  step "building the base system (debootstrap --variant=minbase bookworm $mirror)"
  if ! command -v debootstrap >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends debootstrap >/dev/null
  fi
  tmp=$(mktemp -d "$cache/base.XXXX")
  if ! debootstrap --variant=minbase bookworm "$tmp" "$mirror" >"$cache/debootstrap.log" 2>&1; then
    echo "fresh-machine-test: debootstrap failed, see $cache/debootstrap.log" >&2
    rm -rf "$tmp"
    exit 2
  fi
  # The same Debian package sources as this machine.
  if ls /etc/apt/sources.list.d/*.sources >/dev/null 2>&1; then
    cp /etc/apt/sources.list.d/*.sources "$tmp/etc/apt/sources.list.d/"
    rm -f "$tmp/etc/apt/sources.list"
  fi
  rm -rf "$tmp/var/cache/apt/archives"/*.deb
  tar -C "$tmp" -cf "$base.part" . && mv "$base.part" "$base"
  rm -rf "$tmp"
  step_done "base system"
fi

root=""
mounted=()
cleanup() {
  local i pid
  # Whatever still runs inside the root (a command interrupted half-way) would keep its
  # mounts busy.
  if [ -n "$root" ]; then
    for pid in /proc/[0-9]*; do
      [ "$(readlink "$pid/root" 2>/dev/null)" = "$root" ] && kill -9 "${pid#/proc/}" 2>/dev/null
    done
  fi
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    umount "${mounted[i]}" 2>/dev/null || umount -l "${mounted[i]}" 2>/dev/null || true
  done
  mounted=()
  [ -n "$root" ] && [ -d "$root" ] || return 0
  # Never delete through a mount that is still there (it would reach the host's /dev).
  if awk -v r="$root/" 'index($2 "/", r) == 1 {found = 1} END {exit !found}' /proc/self/mounts; then
    echo "fresh-machine-test: something is still mounted under $root; not deleting it" >&2
  elif [ -n "${KEEP:-}" ]; then
    echo "fresh-machine-test: kept $root"
  else
    rm -rf "$root"
  fi
  root=""
}
trap cleanup EXIT
trap 'exit 130' INT TERM

total_start=$SECONDS
for command in "${commands[@]}"; do
  cleanup
  step "new root for '$command'"
  root=$(mktemp -d "$cache/root.XXXX")
  tar -C "$root" -xf "$base"
  cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
  git clone -q "$project" "$root/project"
  for m in proc sys dev; do
    mount --bind "/$m" "$root/$m"
    mounted+=("$root/$m")
  done
  # apt's downloads are kept between runs; nothing else is shared with the host.
  mount --bind "$cache/archives" "$root/var/cache/apt/archives"
  mounted+=("$root/var/cache/apt/archives")
  step_done "new root"

  step "'$command'"
  # In the background and waited for, so that an INT or TERM reaches the trap at once.
  chroot "$root" /usr/bin/env -i HOME=/root TERM=dumb LANG=C.UTF-8 \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    bash -c "cd /project && $command" </dev/null &
  rc=0
  wait $! || rc=$?
  step_done "'$command' (exit $rc)"
  if ((rc != 0)); then
    echo "fresh-machine-test: '$command' failed with exit $rc on a fresh Debian 12 system" >&2
    exit "$rc"
  fi
done
echo "=== fresh machine: all ${#commands[@]} commands passed in $((SECONDS - total_start)) s"
