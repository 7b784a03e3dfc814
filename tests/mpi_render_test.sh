#!/usr/bin/env bash
# ctest mpi.render_{frames,split}_ranks_N: `mpirun -n N phongcl render` against one process.
# Usage: mpi_render_test.sh MPIEXEC TOOL MAKE_FRAMES WORK_DIR RANKS
# Frames dealt to the ranks and a frame split into bands must give the bytes one process
# writes; an input error on any rank must stop the job with exit 1, one line naming the
# frame's file, and no output for that frame.
set -euo pipefail
mpiexec=$1 tool=$2 make_frames=$3 work=$4 ranks=$5
rm -rf "$work" && mkdir -p "$work/one" "$work/mpi"
fail() { echo "FAIL: $*" >&2; exit 1; }
run_mpi() { "$mpiexec" -q --oversubscribe -n "$ranks" "$tool" "$@"; }

"$make_frames" "$work" 5 160x96 40 >/dev/null
"$tool" render --gbuffer "$work/g_%04d.exr" --scene "$work/s_%04d.json" \
  --out "$work/one/o_%04d.exr" --frames 1-5 >/dev/null
run_mpi render --gbuffer "$work/g_%04d.exr" --scene "$work/s_%04d.json" \
  --out "$work/mpi/o_%04d.exr" --frames 1-5 >"$work/frames.out"
grep -q "wrote 5 frames: .* ($ranks ranks" "$work/frames.out" || fail "no summary: $(cat "$work/frames.out")"
for frame in 0001 0002 0003 0004 0005; do
  cmp "$work/one/o_$frame.exr" "$work/mpi/o_$frame.exr" || fail "frame $frame differs"
done

# One frame in bands over the ranks, with every AOV (parts and the light-count heat map).
"$tool" render --gbuffer "$work/g_0002.exr" --scene "$work/s_0002.json" --out "$work/one.exr" \
  --aov all >/dev/null
run_mpi render --gbuffer "$work/g_0002.exr" --scene "$work/s_0002.json" --out "$work/split.exr" \
  --aov all --split-frame >"$work/split.out"
cmp "$work/one.exr" "$work/split.exr" || fail "the split frame differs"
cmp "$work/one.exr.lightcount.png" "$work/split.exr.lightcount.png" || fail "the heat map differs"

# A corrupt frame 3: exit 1, one line naming it, no o_0003.exr and no temporary left.
echo "not an image" >"$work/g_0003.exr"
mkdir -p "$work/bad"
set +e
run_mpi render --gbuffer "$work/g_%04d.exr" --scene "$work/s_%04d.json" \
  --out "$work/bad/o_%04d.exr" --frames 1-5 >/dev/null 2>"$work/bad.err"
status=$?
set -e
[ "$status" -eq 1 ] || fail "exit $status for a corrupt frame"
[ "$(wc -l <"$work/bad.err")" -eq 1 ] || fail "not one line: $(cat "$work/bad.err")"
grep -q "g_0003.exr" "$work/bad.err" || fail "the line does not name g_0003.exr: $(cat "$work/bad.err")"
[ ! -e "$work/bad/o_0003.exr" ] || fail "o_0003.exr was written"
if ls "$work/bad" | grep -q tmp; then fail "a temporary file was left"; fi

set +e
run_mpi render --gbuffer "$work/g_0003.exr" --scene "$work/s_0003.json" --out "$work/bad/split.exr" \
  --split-frame >/dev/null 2>"$work/bad_split.err"
status=$?
set -e
[ "$status" -eq 1 ] || fail "exit $status for a corrupt split frame"
[ "$(wc -l <"$work/bad_split.err")" -eq 1 ] || fail "not one line: $(cat "$work/bad_split.err")"
grep -q "g_0003.exr" "$work/bad_split.err" || fail "the line does not name g_0003.exr"
[ ! -e "$work/bad/split.exr" ] || fail "split.exr was written"
echo "mpirun -n $ranks: 5 frames and a split frame byte-identical to one process; errors stop the job"
