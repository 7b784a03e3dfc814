// Private: a frame cut into bands of whole rows, and the bands' images and statistics put
// back together, for every caller that shades a frame in parts: Context (buffers too large
// for the device), DeviceGroup (several devices on one frame), shade_to_exr (each band
// written as it is shaded) and the tool's --split-frame (a band per MPI rank). Every pixel
// is shaded alone, so any cut gives the same pixels; bands are cut in whole culling tiles
// (band_row_step) so that each band's tiles are those of the whole frame.
#pragma once

#include <cstdint>
#include <phongcl/device_group.hpp>
#include <phongcl/types.hpp>
#include <vector>

namespace phongcl::detail {

// Bands are cut in steps of this many rows (here and in split_rows, device_group.hpp): the
// side of a default culling tile (TileLights::tile_shift), so that a band's tiles are the
// frame's. Rows are padded to whole vectors one by one (Context's row stride), so no cut
// leaves a vector part empty.
int band_row_step();

// `height` rows in bands of `band_rows` (a multiple of band_row_step(), but the last); one
// band of no rows for a frame of none.
std::vector<RowBand> bands_of(int height, int band_rows);

// Copies `band`'s image into rows band.first_row.. of `frame` (width x height pixels),
// which the first band pasted (first_row 0, or frame without channels) shapes, keeping
// the memory `frame` has: the bands cover every row, so nothing is filled beforehand.
void paste_band(const Image& band_image, const RowBand& band, int width, int height, Image& frame);

// The most rows of `width` pixels padded to `row_pixels` on the device that one shade's
// buffers take on a device with these limits (0: none): every per-pixel buffer is a plane
// of floats (positions, normals, material, the colour-pass factors, the output channels).
// The frame's height where they all fit; else whole steps, at least one.
int rows_that_fit(int height, std::size_t row_pixels, std::size_t output_channels,
                  int colour_pass_kinds, std::uint64_t max_allocation_bytes,
                  std::uint64_t global_memory_bytes);

// Device memory of one shade's per-pixel buffers: output (one buffer) and all of them.
struct PlaneBytes {
  std::uint64_t output = 0;
  std::uint64_t all = 0;
};
PlaneBytes plane_bytes(std::size_t padded_pixels, std::size_t output_channels,
                       int colour_pass_kinds);

// Bands shaded one after another (Context's bands, shade_to_exr's): times add up.
void add_sequential_band(ShadeStats& total, const ShadeStats& band);
// Bands shaded at the same time on a DeviceGroup's members: the slowest band's times.
void add_parallel_band(ShadeStats& total, const ShadeStats& band);

}  // namespace phongcl::detail
