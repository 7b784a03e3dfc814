#!/usr/bin/env bash
# ctest mpi.two_hosts: mpi_render_test.sh's checks (frames byte-identical to one process,
# a split frame, an input error stopping the job) with the ranks on two hosts: two network
# namespaces joined by a veth pair, so that the ranks talk over TCP only (no shared-memory
# transport) and rank 0's mpirun starts the other host's daemon through a launcher, as
# ssh would. Both hosts see this machine's file system, as a cluster's shared one.
# Usage: mpi_two_hosts_test.sh MPIEXEC TOOL MAKE_FRAMES WORK_DIR RANKS
# Skipped (exit 77) where network namespaces cannot be made or kept private: not root, no
# iproute2, a container without the right to, or a chroot (the fresh-machine stage's).
set -euo pipefail
mpiexec=$1 tool=$2 make_frames=$3 work=$4 ranks=$5
skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "needs root to make network namespaces"
command -v ip >/dev/null || skip "needs ip (iproute2)"
# In a mount namespace of its own: `ip netns add` mounts under /run/netns, and those mounts
# (with the namespaces they hold) go when the test's processes do, however it ends, and
# never show on the machine (or in a fresh-machine chroot, which must unmount all to go).
if [ -z "${PHONGCL_OWN_MOUNTS:-}" ]; then
  unshare --mount --propagation private true 2>/dev/null || skip "cannot make a private mount namespace (in a chroot, / is not a mount point)"
  PHONGCL_OWN_MOUNTS=1 exec unshare --mount --propagation private "$0" "$@"
fi

# Names unique to this run (network interface names have at most 15 characters).
host_a=pcl$$a host_b=pcl$$b
cleanup() {
  ip netns del "$host_a" 2>/dev/null || true
  ip netns del "$host_b" 2>/dev/null || true
}
trap cleanup EXIT
ip netns add "$host_a" 2>/dev/null || skip "cannot make network namespaces here"
ip netns add "$host_b"
ip link add "$host_a" type veth peer name "$host_b"
ip link set "$host_a" netns "$host_a"
ip link set "$host_b" netns "$host_b"
ip -n "$host_a" addr add 10.77.0.1/24 dev "$host_a"
ip -n "$host_b" addr add 10.77.0.2/24 dev "$host_b"
for host in "$host_a" "$host_b"; do
  ip -n "$host" link set "$host" up
  ip -n "$host" link set lo up
done

# Open MPI's rsh launcher runs `AGENT HOST COMMAND...`; this agent enters the host's
# namespace where ssh would log in.
launch=$work.launch
mkdir -p "$launch"
cat >"$launch/agent" <<AGENT
#!/bin/sh
host=\$1; shift
case \$host in
  10.77.0.1) exec ip netns exec $host_a sh -c "\$*" ;;
  10.77.0.2) exec ip netns exec $host_b sh -c "\$*" ;;
esac
echo "agent: no host \$host" >&2; exit 1
AGENT
# mpirun on host a, ranks placed on the hosts in turn, TCP between them.
cat >"$launch/mpiexec" <<MPIEXEC
#!/bin/sh
exec ip netns exec $host_a "$mpiexec" --bind-to none --map-by node \
  --host 10.77.0.1:8,10.77.0.2:8 --mca plm_rsh_agent "$launch/agent" \
  --mca btl tcp,self --mca btl_tcp_if_include 10.77.0.0/24 \
  --mca oob_tcp_if_include 10.77.0.0/24 "\$@"
MPIEXEC
chmod +x "$launch/agent" "$launch/mpiexec"
"$(dirname "$0")/mpi_render_test.sh" "$launch/mpiexec" "$tool" "$make_frames" "$work" "$ranks"
# Both hosts took frames (the dealer answers while rank 0 shades).
grep -q "frames per rank: [1-9][0-9]*, [1-9]" "$work/frames.out" ||
  { echo "FAIL: a host took no frame: $(cat "$work/frames.out")" >&2; exit 1; }
echo "over two hosts (network namespaces, TCP): $(cat "$work/frames.out")"
