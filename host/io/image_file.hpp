// Private helpers shared by the file readers and writers (scene_io.cpp, gbuffer_io.cpp,
// image_io.cpp). The OpenImageIO ones are defined in image_io.cpp.
#pragma once

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdint>
#include <functional>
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

// A material index as stored (a float, or an integer channel's value): the nearest
// integer; NaN and negative values are background (-1). One at or past `limit` (the most
// materials a scene may have, Limits::max_materials; +Inf too) can never name a material:
// Error naming `path`, the pixel and the value.
int32_t material_index(double value, std::size_t limit, const std::string& path, std::size_t x,
                       std::size_t y);

// Where read_planes puts one channel: floats, or material indices (by material_index, up
// to material_limit). The vector grows as rows are read, to width * row_count values.
struct PlaneTarget {
  std::vector<float>* values = nullptr;
  std::vector<int32_t>* material_indices = nullptr;
  std::size_t material_limit = 0;
};

// Reads channels [begin, end) of rows [first_row, first_row + row_count) of a subimage's
// data window, scan lines or tiles, into planes: planes[c - begin] receives width *
// row_count values, row-major (the caller checks the rows: rows_within). Integer channels
// are read by value, others as float. The file is read in strips of rows, and the planes
// grow strip by strip, so that a truncated file or one whose header claims more than it
// holds makes it allocate little more than what was read; rows outside the range are not
// decoded (but for the blocks of lines or tiles they share). Throws Error naming `path`
// when the pixels cannot be read (a truncated or corrupt file), memory runs out, the
// image is deep or volumetric, or its tiles are larger than 2^22 pixels.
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

// OpenEXR's blocks are 1 to 32 lines (but for DWAB's 256): strips of a multiple of this
// many rows give the same file whatever their height.
constexpr int kExrBlockRows = 32;

// Rows per strip of `width` pixels of `channels` floats when files are read and written
// strip by strip: about 16 MiB, a multiple of kExrBlockRows rows, 32 to 256 rows.
int strip_rows(std::size_t width, std::size_t channels);

// The file name's extension in lower case, with its dot (".exr"), or "" where it has none.
std::string lower_extension(const std::string& path);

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
