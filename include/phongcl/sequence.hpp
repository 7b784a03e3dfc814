#pragma once

#include <functional>
#include <phongcl/device_group.hpp>
#include <phongcl/export.hpp>
#include <phongcl/io.hpp>
#include <phongcl/types.hpp>
#include <string>

namespace phongcl {

// `pattern` with its frame-number conversion replaced by `frame`: "%d", or "%0Nd" for N
// digits with leading zeros (printf's meaning); "%%" is a literal "%". A pattern without a
// conversion is returned as it is. Throws Error for any other use of "%" or a second
// conversion.
PHONGCL_API std::string frame_path(const std::string& pattern, int frame);
PHONGCL_API bool has_frame_number(const std::string& pattern);

// "1-16" -> {1, 16}; "7" -> {7, 7}. Throws Error for anything else or first > last.
PHONGCL_API std::pair<int, int> parse_frame_range(const std::string& text);

// A numbered sequence of frames shaded with one set of devices: the programs are built
// once. EXR outputs (without the light-count AOV) are written band by band as
// shade_file_to_exr writes them, so that a sequence holds bands, not whole frames: a
// G-buffer with a file per frame is read band by band too, one without a frame number is
// loaded once and kept. Other outputs are shaded whole, frame k+1 loaded and frame k-1
// written while frame k is shaded. Every output equals what load_gbuffer, load_scene,
// shade and save_image give for that frame alone.
struct SequenceOptions {
  std::string gbuffer_pattern;  // e.g. "in/g_%04d.exr"; without a number: one G-buffer
  std::string scene_pattern;    // e.g. "scenes/s_%04d.json"; without a number: one scene
  std::string out_pattern;      // e.g. "out/o_%04d.exr"; needs a number for several frames
  int first_frame = 1;
  int last_frame = 1;
  ShadeOptions shade;
  SaveOptions save;
  Limits limits;
  // Called after each frame is written, with the frames written so far and the total.
  std::function<void(int frames_done, int frame_count)> progress;
  // Called once per frame after its image is written, with the image (empty for a frame
  // written in bands) and its statistics (the pairs and stages where
  // `shade.collect_stats`), from the thread that saved it.
  std::function<void(int frame, const Image& image, const ShadeStats& stats)> frame_written;
  // Where set, the frames are those it returns, one call per frame (from the calling
  // thread, while the frame before is shaded), until it returns one outside first..last:
  // how several processes share out a range (mpirun). Unset: first..last in order.
  std::function<int()> next_frame;
};

PHONGCL_API void render_sequence(DeviceGroup& devices, const SequenceOptions& sequence);

// Shades a frame and writes it to the EXR file `path` band by band: each band of
// `band_rows` rows (a multiple of 32; 0 chooses about 16 MiB of colour, but two pixels per
// light at least, as each band handles every light again) is written as soon
// as it is shaded, while the next one is shaded, so that the whole image is never in
// memory (large frames, docs/api.md). The file's bytes are those save_image writes of
// devices.shade's image; the statistics returned sum the bands (`bands` counts them where
// more than one). Errors are shade's and save_image's: nothing is written under `path`
// unless every band was shaded. No light-count AOV (its tiles are the whole frame's).
PHONGCL_API ShadeStats shade_to_exr(DeviceGroup& devices, const GBuffer& gbuffer,
                                    const Scene& scene, const ShadeOptions& options,
                                    const std::string& path, const SaveOptions& save = {},
                                    int band_rows = 0);
// The same from the G-buffer file `gbuffer_path`, each band's rows read as the band is
// needed (load_gbuffer_rows), so that neither the image nor the G-buffer is ever whole in
// memory, and reading overlaps shading and writing. The bytes are those of load_gbuffer,
// shade and save_image; a bad material index stops it at its band, nothing written.
PHONGCL_API ShadeStats shade_file_to_exr(DeviceGroup& devices, const std::string& gbuffer_path,
                                         const Scene& scene, const ShadeOptions& options,
                                         const std::string& path, const SaveOptions& save = {},
                                         const Limits& limits = {}, int band_rows = 0);

}  // namespace phongcl
