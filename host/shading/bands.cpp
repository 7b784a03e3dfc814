#include "bands.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "culling.hpp"

namespace phongcl::detail {

int band_row_step() { return 1 << TileLights{}.tile_shift; }

std::vector<RowBand> bands_of(int height, int band_rows) {
  std::vector<RowBand> bands;
  if (height <= 0) return {RowBand{}};
  for (int first = 0; first < height; first += band_rows) {
    bands.push_back({first, std::min(band_rows, height - first)});
  }
  return bands;
}

}  // namespace phongcl::detail

namespace phongcl {

std::vector<RowBand> split_rows(int height, const std::vector<double>& weights) {
  const int step = detail::band_row_step();
  const long steps = height / step;
  const double total_weight = std::accumulate(weights.begin(), weights.end(), 0.0);
  std::vector<RowBand> bands(weights.size());
  double cumulative_weight = 0;
  long previous_boundary = 0;
  for (std::size_t band = 0; band < weights.size(); ++band) {
    cumulative_weight += weights[band];
    const long boundary = band + 1 == weights.size()
                              ? steps
                              : std::lround(double(steps) * cumulative_weight / total_weight);
    bands[band] = {int(previous_boundary * step), int((boundary - previous_boundary) * step)};
    previous_boundary = boundary;
  }
  if (!bands.empty()) bands.back().rows += height - int(steps * step);
  return bands;
}

}  // namespace phongcl

namespace phongcl::detail {

void paste_band(const Image& band_image, const RowBand& band, int width, int height, Image& frame) {
  if (band.first_row == 0 || frame.channels.empty()) {
    frame.width = width;
    frame.height = height;
    frame.channels = band_image.channels;
    frame.planes.resize(frame.channels.size() * frame.pixel_count());
  }
  const std::size_t offset = std::size_t(band.first_row) * std::size_t(width);
  for (std::size_t c = 0; c < frame.channels.size(); ++c) {
    std::copy(band_image.plane(c), band_image.plane(c) + band_image.pixel_count(),
              frame.plane(c) + offset);
  }
}

PlaneBytes plane_bytes(std::size_t padded_pixels, std::size_t output_channels,
                       int colour_pass_kinds) {
  const std::uint64_t plane = std::uint64_t(padded_pixels) * sizeof(float);
  const std::uint64_t planes_in = 7 + 3 * std::uint64_t(colour_pass_kinds);  // + material
  return {plane * output_channels, plane * (output_channels + planes_in)};
}

int rows_that_fit(int height, std::size_t row_pixels, std::size_t output_channels,
                  int colour_pass_kinds, std::uint64_t max_allocation_bytes,
                  std::uint64_t global_memory_bytes) {
  const PlaneBytes row = plane_bytes(row_pixels, output_channels, colour_pass_kinds);
  std::uint64_t rows = std::uint64_t(height);
  if (max_allocation_bytes > 0) rows = std::min(rows, max_allocation_bytes / row.output);
  // Half the device's memory for a shade's buffers: the lists and the program need room.
  if (global_memory_bytes > 0) rows = std::min(rows, global_memory_bytes / 2 / row.all);
  if (rows >= std::uint64_t(height)) return height;
  const std::uint64_t step = std::uint64_t(band_row_step());
  return int(std::max(step, rows / step * step));  // below one step: the shade refuses it
}

namespace {

// Bands may cull with tiles of different heights: the shortest is reported.
void add_band_tiles(ShadeStats& total, const ShadeStats& band) {
  total.tile_size = band.tile_size;
  if (band.tile_rows > 0 && (total.tile_rows == 0 || band.tile_rows < total.tile_rows)) {
    total.tile_rows = band.tile_rows;
  }
}

}  // namespace

void add_sequential_band(ShadeStats& total, const ShadeStats& band) {
  total.pairs_total += band.pairs_total;
  total.pairs_evaluated += band.pairs_evaluated;
  add_band_tiles(total, band);
  total.seconds_cull += band.seconds_cull;
  total.seconds_build += band.seconds_build;
  total.seconds_upload += band.seconds_upload;
  total.seconds_kernel += band.seconds_kernel;
  total.seconds_read_back += band.seconds_read_back;
  total.seconds_shade += band.seconds_shade;
  total.bands += std::max(1, band.bands);
}

void add_parallel_band(ShadeStats& total, const ShadeStats& band) {
  total.pairs_total += band.pairs_total;
  total.pairs_evaluated += band.pairs_evaluated;
  add_band_tiles(total, band);
  total.seconds_cull = std::max(total.seconds_cull, band.seconds_cull);
  total.seconds_build = std::max(total.seconds_build, band.seconds_build);
  total.seconds_upload = std::max(total.seconds_upload, band.seconds_upload);
  total.seconds_kernel = std::max(total.seconds_kernel, band.seconds_kernel);
  total.seconds_read_back = std::max(total.seconds_read_back, band.seconds_read_back);
  total.seconds_shade = std::max(total.seconds_shade, band.seconds_shade);
  total.bands = std::max(total.bands, band.bands);
}

}  // namespace phongcl::detail
