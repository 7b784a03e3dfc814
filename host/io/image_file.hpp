// Private helpers shared by the file readers and writers (scene_io.cpp, gbuffer_io.cpp,
// image_io.cpp). The OpenImageIO ones are defined in image_io.cpp.
#pragma once

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <phongcl/error.hpp>
#include <phongcl/types.hpp>
#include <string>
#include <vector>

namespace phongcl::detail {

// Error messages are one line (the tool prints them as is); library messages may not be.
inline std::string one_line(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

// Opens an image file for reading with the OpenImageIO reader named `format` ("openexr"), or
// with whichever reader accepts the file when `format` is empty. An OpenEXR file's headers are
// checked first (exr_check.hpp), its data windows against `limits`. Throws Error naming the
// file when it is missing, corrupt, beyond the limits or refused by the reader.
std::unique_ptr<OIIO::ImageInput> open_image(const std::string& path, const Limits& limits,
                                             const std::string& format = "");

// The specs of every subimage (the parts of a multi-part EXR), in file order.
std::vector<OIIO::ImageSpec> subimage_specs(OIIO::ImageInput& input);

// Material indices are stored as float: the nearest integer; non-finite and negative
// values are background (-1).
inline int32_t material_index_from_float(float value) {
  if (!std::isfinite(value)) return -1;
  const double rounded = std::nearbyint(double(value));
  if (rounded < 0) return -1;
  return int32_t(std::min(rounded, double(std::numeric_limits<int32_t>::max())));
}

// Where read_planes puts one channel: width * height floats, or material indices.
struct PlaneTarget {
  float* values = nullptr;
  int32_t* material_indices = nullptr;  // converted by material_index_from_float
};

// Reads channels [begin, end) of rows [first_row, first_row + row_count) of a subimage's
// data window into planes: planes[c - begin] receives width * row_count values,
// row-major (the caller checks the rows: rows_within). The file is read in strips of
// rows, so that besides the planes only one strip of pixels is held at a time; rows
// outside the range are not decoded (but for the blocks of lines they share). Throws
// Error naming `path` when the pixels cannot be read (a truncated or corrupt file) or the
// image is deep or volumetric.
void read_planes(OIIO::ImageInput& input, const std::string& path, int subimage, int begin, int end,
                 const std::vector<PlaneTarget>& planes, int first_row, int row_count);

// The number of rows of [first_row, first_row + row_count) (row_count < 0: to the last
// row) of an image `height` rows high; throws Error naming `path` where they are not
// within it.
inline int rows_within(const std::string& path, int first_row, int row_count, int height) {
  if (row_count < 0) row_count = height - first_row;
  if (first_row < 0 || first_row + row_count > height) {
    throw Error(path + ": rows " + std::to_string(first_row) + " to " +
                std::to_string(first_row + row_count) + " are not within its " +
                std::to_string(height) + " rows");
  }
  return row_count;
}

// Rows per strip of `width` pixels of `channels` floats when files are read and written
// strip by strip: about 16 MiB, a multiple of 32 rows, 32 to 256 rows.
int strip_rows(std::size_t width, std::size_t channels);

// Throws Error naming `path` unless it names an .exr file in a directory that exists and
// `compression` is one of "zip", "piz", "dwaa", "none".
void check_exr_output(const std::string& path, const std::string& compression);

// Rows [first_row, first_row + rows) of `image`, its channels interleaved, into `strip`.
void interleave_rows(const Image& image, int first_row, int rows, float* strip);

// Writes a single-part float32 OpenEXR file of width x height pixels with these channels,
// strip by strip: fill_strip(first_row, rows, strip) puts those rows' pixels, channels
// interleaved, into `strip` (rows of strip_height, the last one shorter). Under a
// temporary name renamed into place; throws Error naming `path`. The bytes do not depend
// on strip_height where it is a multiple of 32 (OpenEXR's blocks).
void write_float_exr_strips(const std::string& path, int width, int height,
                            const std::vector<std::string>& channels,
                            const std::string& compression, int strip_height,
                            const std::function<void(int, int, float*)>& fill_strip);

// Writes every channel of `image` as a single-part float32 OpenEXR file with the given
// compression ("zip", "piz", "dwaa", "none"), in strips of rows, under a temporary name
// renamed into place. Throws Error naming `path`.
void write_float_exr(const Image& image, const std::string& path,
                     const std::string& compression = "zip");

}  // namespace phongcl::detail
