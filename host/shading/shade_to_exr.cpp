// A frame shaded in bands of rows, each written to its EXR file as soon as it is shaded
// (include/phongcl/sequence.hpp): the whole image is never in memory.

#include <future>
#include <phongcl/error.hpp>
#include <phongcl/sequence.hpp>

#include "band_stats.hpp"
#include "image_file.hpp"

namespace phongcl {

void shade_to_exr(DeviceGroup& devices, const GBuffer& gbuffer, const Scene& scene,
                  const ShadeOptions& options, const std::string& path, const SaveOptions& save,
                  int band_rows) {
  if (options.light_count_aov) {
    throw Error(path + ": shade_to_exr has no light-count AOV (its tiles are the whole " +
                "frame's); use shade and save_image");
  }
  if (band_rows < 0 || band_rows % 32 != 0) {
    throw Error(path + ": bands of " + std::to_string(band_rows) +
                " rows (expected a multiple of 32, or 0 to choose)");
  }
  detail::check_exr_output(path, save.compression);
  if (gbuffer.width <= 0 || gbuffer.height <= 0 || !gbuffer.planes_match_size()) {
    // Not cut into bands: the shade says what is wrong with it.
    save_image(devices.shade(gbuffer, scene, options), path, save);
    return;
  }
  // On the whole frame, so that an error names the frame's pixel, not a band's.
  validate_scene(scene);
  validate_material_indices(gbuffer, scene.materials.size());
  // About 16 MiB of colour per band by default.
  if (band_rows == 0) band_rows = detail::strip_rows(std::size_t(gbuffer.width), 3);

  struct Band {
    Image image;
    ShadeStats stats;
  };
  auto shade_band = [&](int first_row) {
    Band band;
    ShadeOptions band_options = options;
    band_options.stats = options.stats != nullptr ? &band.stats : nullptr;
    band.image =
        devices.shade(gbuffer.rows(first_row, std::min(band_rows, gbuffer.height - first_row)),
                      scene, band_options);
    return band;
  };
  ShadeStats total;
  auto take = [&](std::future<Band>& next) {
    Band band = next.get();
    if (options.stats != nullptr) detail::add_sequential_band(total, band.stats);
    return band;
  };
  // The first band gives the channels; while a band is written, the next one is shaded.
  std::future<Band> next = std::async(std::launch::async, shade_band, 0);
  Band current = take(next);
  if (band_rows < gbuffer.height) next = std::async(std::launch::async, shade_band, band_rows);
  detail::write_float_exr_strips(
      path, gbuffer.width, gbuffer.height, current.image.channels, save.compression, band_rows,
      [&](int first_row, int rows, float* strip) {
        if (first_row > 0) {
          current = take(next);
          if (first_row + band_rows < gbuffer.height)
            next = std::async(std::launch::async, shade_band, first_row + band_rows);
        }
        detail::interleave_rows(current.image, 0, rows, strip);
      });
  if (options.stats != nullptr) {
    if (total.bands == 1) total.bands = 0;  // one band: as shade reports it
    *options.stats = total;
  }
}

}  // namespace phongcl
