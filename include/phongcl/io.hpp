#pragma once

#include <phongcl/export.hpp>
#include <phongcl/types.hpp>
#include <string>
#include <utility>
#include <vector>

namespace phongcl {

// Scene JSON (docs/formats.md). Unknown keys, wrong types, wrong vector lengths and
// values outside the model's domain are errors naming the file and the key, and so are
// inputs beyond `limits`.
PHONGCL_API Scene load_scene(const std::string& path, const Limits& limits = {});
PHONGCL_API Scene parse_scene(const std::string& json_text, const std::string& where = "scene",
                              const Limits& limits = {});
PHONGCL_API void save_scene(const Scene& scene, const std::string& path);

// G-buffer EXR (docs/formats.md): positions P.X/P.Y/P.Z, normals N.X/N.Y/N.Z, optional
// "material" (else Blender's "<layer>.IndexMA.X"); also x/y/z and r/g/b suffixes (any
// case) and Blender's multilayer "<layer>.Position.X" / "<layer>.Normal.X" (first layer
// found). `colour_passes` names the colour passes to read ("DiffCol": channels
// DiffCol.R/G/B or <layer>.DiffCol.R/G/B), usually colour_passes_used(scene); a missing
// one is an error naming the pass and the file. A G-buffer beyond `limits` is refused
// from its header, before any pixel is read.
PHONGCL_API GBuffer load_gbuffer(const std::string& path, const Limits& limits = {},
                                 const std::vector<std::string>& colour_passes = {});
// The same with the colour passes the scene's materials name (colour_passes_used(scene)):
// what shading the file with that scene needs.
PHONGCL_API GBuffer load_gbuffer(const std::string& path, const Scene& scene,
                                 const Limits& limits = {});
// Rows [first_row, first_row + row_count) of a G-buffer file only (row_count < 0: to the
// last row): the other rows are not decoded, but for the blocks of lines they share with
// these (16 rows for zip). For several processes that each shade a band of one large frame.
// The result's first_row is `first_row`. The same errors as load_gbuffer, and rows outside
// the file's.
PHONGCL_API GBuffer load_gbuffer_rows(const std::string& path, int first_row, int row_count,
                                      const Limits& limits = {},
                                      const std::vector<std::string>& colour_passes = {});
// The width and height of a G-buffer file, from its header (refused beyond `limits`).
PHONGCL_API std::pair<int, int> gbuffer_size(const std::string& path, const Limits& limits = {});
// Writes P.X P.Y P.Z N.X N.Y N.Z material and each colour pass's <name>.R/G/B as float
// channels.
PHONGCL_API void save_gbuffer(const GBuffer& gbuffer, const std::string& path);

struct SaveOptions {
  float exposure = 0;               // stops, applied before clamping for 8-bit outputs
  std::string compression = "zip";  // EXR outputs: "zip", "piz", "dwaa" (lossy) or "none"
};

// ".exr": linear float32, every channel of the image. ".png"/".jpg"/".jpeg": R, G, B
// times 2^exposure, clamped to [0, 1], sRGB-encoded, 8 bits. The file is written under a
// temporary name and renamed into place, so no half-written output is left.
PHONGCL_API void save_image(const Image& image, const std::string& path,
                            const SaveOptions& options = {});
// An image file (EXR, PNG...), every channel as float, for tests and comparisons; refused
// beyond `limits` (max width, height and pixels) from its header.
PHONGCL_API Image load_image(const std::string& path, const Limits& limits = {});

// The temporary files that save_image, save_gbuffer and save_scene write beside an output
// ("<stem>.tmp-<pid>-<n><ext>", renamed into place when complete) outlive a process that
// ends while writing. This removes those beside `outputs` that belong to a process that is
// gone and that no process holds locked, or else (`this_process`) this process's own, for
// a program about to end on a signal (not async-signal-safe: call it from a thread that
// waits for the signal); from then on this process writes no output (a save throws Error),
// so that no temporary appears after they were removed. Other files are never touched.
// Returns how many it removed.
PHONGCL_API std::size_t remove_temporaries(const std::vector<std::string>& outputs,
                                           bool this_process = false);

}  // namespace phongcl
