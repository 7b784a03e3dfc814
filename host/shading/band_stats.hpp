// Private helpers: a shade's statistics from those of its bands of rows.
#pragma once

#include <algorithm>
#include <phongcl/types.hpp>

namespace phongcl::detail {

// Bands shaded one after another (Context's bands, shade_to_exr's): times add up.
inline void add_sequential_band(ShadeStats& total, const ShadeStats& band) {
  total.pairs_total += band.pairs_total;
  total.pairs_evaluated += band.pairs_evaluated;
  total.tile_size = band.tile_size;
  total.seconds_cull += band.seconds_cull;
  total.seconds_build += band.seconds_build;
  total.seconds_upload += band.seconds_upload;
  total.seconds_kernel += band.seconds_kernel;
  total.seconds_read_back += band.seconds_read_back;
  total.seconds_shade += band.seconds_shade;
  total.bands += std::max(1, band.bands);
}

// Bands shaded at the same time on a DeviceGroup's members: the slowest band's times.
inline void add_parallel_band(ShadeStats& total, const ShadeStats& band) {
  total.pairs_total += band.pairs_total;
  total.pairs_evaluated += band.pairs_evaluated;
  total.tile_size = band.tile_size;
  total.seconds_cull = std::max(total.seconds_cull, band.seconds_cull);
  total.seconds_build = std::max(total.seconds_build, band.seconds_build);
  total.seconds_upload = std::max(total.seconds_upload, band.seconds_upload);
  total.seconds_kernel = std::max(total.seconds_kernel, band.seconds_kernel);
  total.seconds_read_back = std::max(total.seconds_read_back, band.seconds_read_back);
  total.seconds_shade = std::max(total.seconds_shade, band.seconds_shade);
  total.bands = std::max(total.bands, band.bands);
}

}  // namespace phongcl::detail
