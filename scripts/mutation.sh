#!/usr/bin/env bash
# Mutation testing: each mutation below changes the kernels or the host in a way that makes
# the model, a guarantee or a skip wrong; the tests named beside it must then fail. The run
# fails unless every mutation is caught.
#
#   scripts/mutation.sh              # every mutation (about 12 minutes on 2 cores)
#   scripts/mutation.sh NAME ...     # only these
#   scripts/mutation.sh --check      # only that every original text is in its file (seconds;
#                                    # ctest mutation.list_matches_the_sources runs it)
#   PHONGCL_MUTATION_FILTER='*' scripts/mutation.sh NAME ...
#                                    # these against one gtest filter instead of their own
#                                    # ('*': the whole test binary)
#
# It works on a copy of the working tree's tracked files in build-mutation/ (the tree itself
# is never changed), builds there once, then for each mutation: applies it (the original
# text must occur in the file, else the list is out of date and the run fails; every
# occurrence is replaced), rebuilds what it touches (a kernel change rebuilds only the
# embedded source and the library), runs the tests, and restores the file.
set -euo pipefail
cd "$(dirname "$0")/.."
work=build-mutation
tree=$work/tree
build=$work/build

# The tests a mutation runs: the suites that check results against the C++ double model,
# closed forms, the stress cases, culling and the error measure.
model_tests='*ClosedForm*:*AgainstReference*:*Stress*:Culling*:*Degenerate*:CompareImages*:*ZeroCopy*:*LightTypes*'

# name | file | original text | mutated text | test filter (default: model_tests)
mutations=(
  "ambient from the mean intensity|host/shading/context.cpp|packed.ambient_intensity[c] += intensity;|packed.ambient_intensity[c] += intensity / double(scene.lights.size());|"
  "mirrored view without its factor 2|kernels/phong.cl|const realv twice_n_dot_v = (realv)2 * dot3(n, v);|const realv twice_n_dot_v = (realv)1 * dot3(n, v);|"
  "lobe chain without the square root of a half shininess|kernels/phong.cl|(halves & 1) ? x * inverse_sqrt(x) : (realv)1;|(realv)1;|*Stress*"
  "lobe rescue ruled out before the light loop|host/shading/context.cpp|2 * alpha * 3e-8 * peak_g * ambient[3] * double(share)|0 * alpha * 3e-8 * peak_g * ambient[3] * double(share)|*Stress*:*ClosedForm*"
  "lobe rescue ruled out before the light loop, per pixel (colour passes)|kernels/phong.cl|(realv)2 * shininess * (realv)3e-8f * peak_g *|(realv)0 * shininess * (realv)3e-8f * peak_g *|*Stress*:*ClosedForm*"
  "pseudo-Lambertian lobe without the cos(theta_n) > 0 gate|kernels/phong.cl|select((realv)0, (realv)1, lit & pixels->lambertian_lobe)|select((realv)0, (realv)1, pixels->lambertian_lobe)|"
  "accurate cosine switched off (precise)|kernels/phong.cl|#define ACCURATE_COS_BELOW 5e-2f|#define ACCURATE_COS_BELOW 0.0f|"
  "range window (d/R)^2 instead of (d/R)^4|kernels/phong.cl|clamp((realv)1 - q2 * q2, (realv)0, (realv)1)|clamp((realv)1 - q2, (realv)0, (realv)1)|"
  "culling margin of the wrong sign|host/shading/culling.cpp|return bound < -kMargin * scale;|return bound < kMargin * scale;|"
  "culling range test without its margin, halved|host/shading/culling.cpp|light.range * (1 + kMargin)|light.range * 0.5|"
  "PoCL's workers never pinned|host/opencl/devices.cpp|setenv(\"POCL_AFFINITY\", \"1\", 0);|(void)0;|PoclPinning.*:DeviceFaults.PoclWorkers*"
  "PoCL's workers pinned where CPUs are held back|host/opencl/devices.cpp|if (!CPU_ISSET(std::size_t(cpu), &allowed)) return false;|if (!CPU_ISSET(std::size_t(cpu), &allowed)) continue;|PoclPinning.*:DeviceFaults.PoclWorkers*"
  "tile row from the column's shift|kernels/phong.cl|const int tile = (row >> tile_rows_shift) * tiles_x|const int tile = (row >> tile_shift) * tiles_x|Culling.*"
  "shorter tiles' reach test halved|host/shading/culling.cpp|return distance_to_box(position, b.low, b.high) <= double(light.reach);|return distance_to_box(position, b.low, b.high) <= 0.5 * double(light.reach);|Culling.*"
  "shorter tiles' lists not filtered|host/shading/culling.cpp|if (in_reach && r == rows_shift) shorter_lists|if (r == rows_shift) shorter_lists|Culling.ShortRanges*"
  "tolerance bound times 10|host/shading/culling.cpp|<= tolerance * b.ambient_low[c] * ambient_total[c]|<= 10 * tolerance * b.ambient_low[c] * ambient_total[c]|"
  "lobe floor times 1000 (precise)|host/shading/context.cpp|: PHONGCL_PRECISE_LOBE_FLOOR;|: PHONGCL_PRECISE_LOBE_FLOOR * 1024;|"
  "lobe floor times 1000 (precise), per pixel (colour passes)|kernels/phong.cl|#define LOBE_FLOOR PHONGCL_PRECISE_LOBE_FLOOR|#define LOBE_FLOOR (PHONGCL_PRECISE_LOBE_FLOOR * 1024)|"
  "zero normals not background|kernels/phong.cl|(raw_normal.x != 0 \| raw_normal.y != 0 \| raw_normal.z != 0) &|(raw_normal.x == raw_normal.x) &|"
  "rows not padded to whole vectors|host/shading/context.cpp|return (std::size_t(width) + vector - 1) / vector * vector;|return std::size_t(width);|"
  "light blocks not summed (only the last block counts)|kernels/phong.cl|diffuse_sum_r += block_diffuse_r;|diffuse_sum_r = block_diffuse_r;|"
  "intensity scaling exponent off by one|host/shading/context.cpp|std::ldexp(double(light.intensity[c]), -packed.intensity_exponent)|std::ldexp(double(light.intensity[c]), -packed.intensity_exponent - 1)|"
  "lobe rescue never taken (fp64 and float-float)|kernels/phong.cl|if (any_lane(needs_double)) {|if (false && any_lane(needs_double)) {|*Stress*:*ClosedForm*"
  "spot cone factor t instead of t^2|kernels/phong.cl|factor *= t * t;|factor *= t;|"
  "spot cone rescue never taken|kernels/phong.cl|if (any_lane(needs_exact)) {|if (false && any_lane(needs_exact)) {|*Stress*"
  "directional light shining the wrong way|kernels/phong.cl|light->x = -light->x, light->y = -light->y, light->z = -light->z;|light->x = light->x, light->y = -light->y, light->z = -light->z;|"
  "attenuation's l and q swapped|kernels/phong.cl|fma(fma((realv)shape[8], towards->distance, (realv)shape[7]),|fma(fma((realv)shape[7], towards->distance, (realv)shape[8]),|"
  "spot culled where its cone still reaches the tile|host/shading/culling.cpp|return std::cos(outer) * across - std::sin(outer) * along > radius;|return std::cos(outer) * across - std::sin(outer) * along > -radius;|"
  "composed colour passes ignored|host/shading/context.cpp|plane[i] = (*plane_of(passes[std::size_t(m)]))[i];|plane[i] = 1.0f;|"
  "negative colour-pass values not background|kernels/phong.cl|geometry &= isfinite(factors[c]) & (factors[c] >= 0);|geometry &= isfinite(factors[c]);|"
  "error measure with a floor of 1e-3 instead of 1e-6|kernels/accuracy.h|#define PHONGCL_ERROR_FLOOR 1e-6|#define PHONGCL_ERROR_FLOOR 1e-3|"
  "banded EXR output repeats its second band|host/shading/shade_to_exr.cpp|next = std::async(std::launch::async, shade_band, index + 1);|next = std::async(std::launch::async, shade_band, std::size_t(1));|ShadeToExr.*"
  "a band of a G-buffer file read from the top|host/io/image_io.cpp|const int y = first_row + first;|const int y = first;|IoTest.*"
  # The host beyond the model (docs/hardening.md, mutation testing): G-buffer files as
  # renderers write them, the scene reader's nesting, tolerance skips, sequences, bands and
  # the tool. Each filter is the tests that catch it.
  "G-buffer channels read in the file's own format (half as float bits)|host/io/image_io.cpp|type, strip.data());|spec.format, strip.data());|RendererFiles.HalfChannels*"
  "data window read from row 0 of the file|host/io/image_io.cpp|spec.y + y_begin, spec.y + y_end, 0, begin, end,|y_begin, y_end, 0, begin, end,|RendererFiles.ADataWindow*"
  "G-buffer width from the display window|host/io/gbuffer_io.cpp|gbuffer.width = main_spec.width;|gbuffer.width = main_spec.full_width;|RendererFiles.ADataWindow*"
  "G-buffer rows from the display window|host/io/gbuffer_io.cpp|row_count = detail::rows_within(path, first_row, row_count, main_spec.height);|row_count = detail::rows_within(path, first_row, row_count, main_spec.full_height);|RendererFiles.ADataWindow*"
  "gbuffer_size from the display window|host/io/gbuffer_io.cpp|return {spec.width, spec.height};|return {spec.full_width, spec.full_height};|RendererFiles.ADataWindow*:RendererFiles.ABorderRender*"
  "header check's width without the data window's x origin|host/io/exr_check.cpp|const std::int64_t width = std::int64_t(part.data_window[2]) - part.data_window[0] + 1;|const std::int64_t width = std::int64_t(part.data_window[2]) + 1;|RendererFiles.ADataWindow*"
  "multilayer and pass names matched in their own case|host/io/gbuffer_io.cpp|base_lower == lower(short_name) \|\| lower(last_component(base)) == lower(long_name);|base_lower == lower(short_name) \|\| last_component(base) == long_name;|RendererFiles.LayerAndPassNames*"
  "a triple's channels grouped by their base's case|host/io/gbuffer_io.cpp|return t.subimage == s && lower(t.base) == base_lower;|return t.subimage == s && t.base == base;|RendererFiles.LayerAndPassNames*"
  "colour-pass channels written in lower case|host/io/gbuffer_io.cpp|for (const char* channel : {\".R\", \".G\", \".B\"}) image.channels.push_back(pass + channel);|for (const char* channel : {\".r\", \".g\", \".b\"}) image.channels.push_back(pass + channel);|RendererFiles.WrittenFiles*"
  "colour passes leave the tolerance skips on|host/shading/context.cpp|job.factors.any() ? 0.0 : options.tolerance, options.culling,|options.tolerance, options.culling,|ToleranceSkips.ColourPasses*"
  "tolerance bound's range window (d/R)^2 instead of (d/R)^4|host/shading/culling.cpp|const double w = std::clamp(1 - q * q * q * q, 0.0, 1.0);|const double w = std::clamp(1 - q * q, 0.0, 1.0);|ToleranceSkips.RangedLights*"
  "tolerance floor from the tile's largest ambient coefficient|host/shading/culling.cpp|b.ambient_low[c] = first ? ambient : std::min(b.ambient_low[c], ambient);|b.ambient_low[c] = first ? ambient : std::max(b.ambient_low[c], ambient);|ToleranceSkips.RangedLights*"
  "tolerance bound without the specular coefficient|host/shading/culling.cpp|const double ambient = m.ambient[c], direct = double(m.diffuse[c]) + m.specular[c];|const double ambient = m.ambient[c], direct = double(m.diffuse[c]);|ToleranceSkips.RangedLights*"
  "skipped contributions not summed (each light held to the tolerance alone)|host/shading/culling.cpp|for (int c = 0; c < 3; ++c) skipped[c] += contribution[k][c];|for (int c = 0; c < 3; ++c) skipped[c] = 0;|ToleranceSkips.*"
  "a shared G-buffer not read again for a later frame's pass|host/shading/sequence.cpp|return gbuffer_->colour_passes.count(pass) == 0;|return gbuffer_->colour_passes.count(pass) != 0;|SequenceFrames.OneGBuffer*"
  "a sequence's G-buffers read without its limits|host/shading/sequence.cpp|sequence.shade, out, sequence.save, sequence.limits)|sequence.shade, out, sequence.save, Limits{})|SequenceFrames.TheLimits*:ToolFrames.TheLimits*"
  "banded frames' statistics not handed to frame_written|host/shading/sequence.cpp|sequence.frame_written(frame, Image{}, stats);|sequence.frame_written(frame, Image{}, ShadeStats{});|SequenceFrames.EachFrame*:ToolFrames.EveryFrame*"
  "whole frames' statistics not handed to frame_written|host/shading/sequence.cpp|save, std::move(image), frame, frame_stats);|save, std::move(image), frame, ShadeStats{});|SequenceFrames.EachFrame*"
  "every sequence shaded whole|host/shading/sequence.cpp|render_in_bands(devices, sequence, frame_count);|render_whole_frames(devices, sequence, frame_count);|Sequence.ExrFramesAreWritten*"
  "bands' evaluated pairs not summed|host/shading/bands.cpp|total.pairs_evaluated += band.pairs_evaluated;|total.pairs_evaluated = band.pairs_evaluated;|BandStats.*"
  "a device group's statistics those of its last band|host/shading/device_group.cpp|detail::add_parallel_band(stats, band.stats);|stats = band.stats;|BandStats.ADeviceGroup*"
  "banded output from a file reads no colour passes|host/shading/shade_to_exr.cpp|const std::vector<std::string> passes = colour_passes_used(scene);|const std::vector<std::string> passes;|RendererFiles.ABorderRender*"
  "tool: output checked against the inputs of the first frame only|tools/phongcl.cpp|for (int frame = frames->first; frame <= frames->second; ++frame) {|for (int frame = frames->first; frame <= frames->first; ++frame) {|ToolFrames.AnOutput*"
  "tool: frames read without the limit options|tools/phongcl.cpp|sequence.limits = frame.limits;|sequence.limits = phongcl::Limits{};|ToolFrames.TheLimits*"
  "tool: render without its --tolerance|tools/phongcl.cpp|options.tolerance = render.tolerance;|options.tolerance = 0;|ToolFrames.EveryFrame*"
  "scene keys given twice let through|host/io/scene_io.cpp|if (seen(index)) problem =|if (false && seen(index)) problem =|IoTest.Scene*"
  "scene numbers written with 6 digits|host/io/scene_io.cpp|std::to_chars(buffer, buffer + sizeof buffer, value);|std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 6);|IoTest.*RoundTrip*"
)

# Splits one entry into name, file, original, mutated, filter ("\|" is a literal bar).
parse_entry() {
  IFS='|' read -r name file original mutated filter <<<"${1//\\|/$'\x1f'}"
  original=${original//$'\x1f'/|}
  mutated=${mutated//$'\x1f'/|}
  name=${name//$'\x1f'/|}
}

# Every original text must occur in its file, checked before anything is built: a stale
# entry fails the run in seconds rather than after the mutations before it.
check_list() {
  local entry stale=0
  for entry in "${mutations[@]}"; do
    parse_entry "$entry"
    if ! FROM=$original python3 -c 'import os, sys; sys.exit(os.environ["FROM"] not in open(sys.argv[1]).read())' "$file"; then
      echo "mutation: '$name': the text to mutate is not in $file any more; update the list" >&2
      stale=1
    fi
  done
  return $stale
}

if [ "${1:-}" = "--check" ]; then
  check_list
  echo "mutation: all ${#mutations[@]} original texts are in their files"
  exit 0
fi
check_list

selected=("$@")
want() {
  ((${#selected[@]} == 0)) && return 0
  local name
  for name in "${selected[@]}"; do [ "$name" = "$1" ] && return 0; done
  return 1
}

start=$SECONDS
echo "=== mutation: copying the tracked files to $tree and building"
rm -rf "$tree"
mkdir -p "$tree" "$build"
# -m: the copy's files are newer than any object in $build, also one that an interrupted
# run compiled from a mutated file (else make would keep that object).
git ls-files -z | tar --null -T - -cf - | tar -xmf - -C "$tree"
cmake -S "$tree" -B "$build" -DCMAKE_BUILD_TYPE=Release -DPHONGCL_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "$(nproc)" --target phongcl_tests phongcl_stress_without_fp64 phongcl_tool \
  phongcl_no_fp64_shim >/dev/null
shim=$(find "$build/tests" -name 'libphongcl_no_fp64_shim.so' | head -n 1)

# Runs the tests of one mutation; true if they pass (the mutation survived). The first
# failing test ends the run: one is enough to catch it, and the stage stays short.
tests_pass() {
  local filter=$1
  "$build/tests/phongcl_tests" --gtest_filter="$filter" --gtest_fail_fast >"$work/last_run.txt" 2>&1 ||
    return 1
  # The device without fp64 takes the float-float rescue: its stress suite counts too.
  if [[ $filter == *Stress* ]]; then
    LD_PRELOAD=$shim "$build/tests/phongcl_stress_without_fp64" >>"$work/last_run.txt" 2>&1 ||
      return 1
  fi
  return 0
}

echo "=== mutation: the unmutated tree must pass"
if ! tests_pass "$model_tests"; then
  echo "mutation: the tests fail before any mutation; see $work/last_run.txt" >&2
  exit 1
fi

caught=0 survived=0 ran=0
report=()
for entry in "${mutations[@]}"; do
  parse_entry "$entry"
  want "$name" || continue
  filter=${PHONGCL_MUTATION_FILTER:-${filter:-$model_tests}}
  ran=$((ran + 1))
  target=$tree/$file
  cp "$target" "$work/original"
  if ! FROM=$original TO=$mutated python3 - "$target" <<'EOF'
import os, sys
path = sys.argv[1]
text = open(path).read()
if os.environ["FROM"] not in text:
    sys.exit(1)
open(path, "w").write(text.replace(os.environ["FROM"], os.environ["TO"]))
EOF
  then
    echo "mutation: '$name': the text to mutate is not in $file any more; update the list" >&2
    exit 1
  fi
  mutation_start=$SECONDS
  if ! cmake --build "$build" -j "$(nproc)" --target phongcl_tests phongcl_stress_without_fp64 phongcl_tool \
    >"$work/last_build.txt" 2>&1; then
    verdict="caught (does not build)"
    caught=$((caught + 1))
  elif tests_pass "$filter"; then
    verdict="SURVIVED"
    survived=$((survived + 1))
  else
    first=$(grep -m1 -E '^\[  FAILED  \]' "$work/last_run.txt" |
      sed 's/^\[  FAILED  \] //; s/, where.*//; s/ ([0-9]* ms)$//' || true)
    verdict="caught by ${first:-?}"
    caught=$((caught + 1))
  fi
  cp "$work/original" "$target"
  report+=("$(printf '%-58s %s (%d s)' "$name" "$verdict" $((SECONDS - mutation_start)))")
  echo "=== mutation: ${report[-1]}"
done
# Leave the copy built as it is checked in.
cmake --build "$build" -j "$(nproc)" --target phongcl_tests phongcl_stress_without_fp64 phongcl_tool >/dev/null

echo
echo "mutations: $ran, caught $caught, survived $survived ($((SECONDS - start)) s)"
printf '  %s\n' "${report[@]}"
((survived == 0))
