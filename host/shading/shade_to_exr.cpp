// A frame shaded in bands of rows, each written to its EXR file as soon as it is shaded
// (include/phongcl/sequence.hpp): the whole image is never in memory, and with
// shade_file_to_exr not the whole G-buffer either.

#include <algorithm>
#include <functional>
#include <future>
#include <phongcl/error.hpp>
#include <phongcl/sequence.hpp>

#include "bands.hpp"
#include "image_file.hpp"

namespace phongcl {
namespace {

// The arguments both entry points check before any work.
void check_banded_output(const ShadeOptions& options, const std::string& path,
                         const SaveOptions& save, int band_rows) {
  if (options.light_count_aov) {
    throw Error(path + ": no light-count AOV in bands (its tiles are the whole frame's); " +
                "use shade and save_image");
  }
  if (band_rows < 0 || band_rows % detail::kExrBlockRows != 0) {
    throw Error(path + ": bands of " + std::to_string(band_rows) +
                " rows (expected a multiple of " + std::to_string(detail::kExrBlockRows) +
                ", or 0 to choose)");
  }
  detail::check_exr_output(path, save.compression);
}

// Rows per band where the caller leaves it to us: about 16 MiB of colour, but at least two
// pixels per light (whole EXR blocks). Each band packs, culls and uploads every light
// again, so a band of fewer pixels than lights would spend more on its lights than on its
// pixels; and a scene that large already holds about as much memory as such a band.
int default_band_rows(int width, int height, const Scene& scene) {
  const std::size_t for_lights = 2 * scene.lights.size() / std::size_t(std::max(1, width));
  const std::size_t block = std::size_t(detail::kExrBlockRows);
  const std::size_t rows = std::max(std::size_t(detail::strip_rows(std::size_t(width), 3)),
                                    (for_lights + block - 1) / block * block);
  return int(std::min(rows, (std::size_t(std::max(1, height)) + block - 1) / block * block));
}

// Rows [first_row, first_row + rows) of the frame's G-buffer.
using BandSource = std::function<GBuffer(int first_row, int rows)>;

// The band loop: while band k is written, band k + 1 is read (from `band_of`) and shaded.
ShadeStats shade_bands_to_exr(DeviceGroup& devices, int width, int height,
                              const BandSource& band_of, const Scene& scene,
                              const ShadeOptions& options, const std::string& path,
                              const SaveOptions& save, int band_rows) {
  if (band_rows == 0) band_rows = default_band_rows(width, height, scene);
  const std::vector<RowBand> bands = detail::bands_of(height, band_rows);
  struct Band {
    Image image;
    ShadeStats stats;
  };
  auto shade_band = [&](std::size_t index) {
    Band band;
    band.stats = devices.shade(band_of(bands[index].first_row, bands[index].rows), scene, options,
                               band.image);
    return band;
  };
  ShadeStats total;
  auto take = [&](std::future<Band>& next) {
    Band band = next.get();
    detail::add_sequential_band(total, band.stats);
    return band;
  };
  // The first band gives the file's channels.
  std::future<Band> next = std::async(std::launch::async, shade_band, std::size_t(0));
  Band current = take(next);
  std::size_t index = 0;
  if (bands.size() > 1) next = std::async(std::launch::async, shade_band, std::size_t(1));
  // Strip k is band k: while it is written, band k + 1 is read and shaded.
  auto fill_strip = [&](int first_row, int rows, float* strip) {
    if (first_row > 0) {
      current = take(next);
      if (++index + 1 < bands.size()) next = std::async(std::launch::async, shade_band, index + 1);
    }
    detail::interleave_rows(current.image, 0, rows, strip);
  };
  detail::write_float_exr_strips(path, width, height, current.image.channels, save.compression,
                                 band_rows, fill_strip);
  if (total.bands == 1) total.bands = 0;  // one band: as shade reports it
  return total;
}

}  // namespace

ShadeStats shade_to_exr(DeviceGroup& devices, const GBuffer& gbuffer, const Scene& scene,
                        const ShadeOptions& options, const std::string& path,
                        const SaveOptions& save, int band_rows) {
  check_banded_output(options, path, save, band_rows);
  if (gbuffer.width <= 0 || gbuffer.height <= 0 || !gbuffer.planes_match_size()) {
    // Not cut into bands: the shade says what is wrong with it.
    Image image;
    const ShadeStats stats = devices.shade(gbuffer, scene, options, image);
    save_image(image, path, save);
    return stats;
  }
  // Before any band is shaded; each band's shade checks its pixels (named by frame row).
  validate_scene(scene);
  return shade_bands_to_exr(
      devices, gbuffer.width, gbuffer.height,
      [&](int first_row, int rows) { return gbuffer.rows(first_row, rows); }, scene, options, path,
      save, band_rows);
}

ShadeStats shade_file_to_exr(DeviceGroup& devices, const std::string& gbuffer_path,
                             const Scene& scene, const ShadeOptions& options,
                             const std::string& path, const SaveOptions& save, const Limits& limits,
                             int band_rows) {
  check_banded_output(options, path, save, band_rows);
  validate_scene(scene);
  const auto [width, height] = gbuffer_size(gbuffer_path, limits);
  const std::vector<std::string> passes = colour_passes_used(scene);
  return shade_bands_to_exr(
      devices, width, height,
      [&](int first_row, int rows) {
        return load_gbuffer_rows(gbuffer_path, first_row, rows, limits, passes);
      },
      scene, options, path, save, band_rows);
}

}  // namespace phongcl
