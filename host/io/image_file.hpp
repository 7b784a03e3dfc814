// Private helpers shared by the file readers and writers (scene_io.cpp, gbuffer_io.cpp,
// image_io.cpp). The OpenImageIO ones are defined in image_io.cpp.
#pragma once

#include <OpenImageIO/imageio.h>

#include <memory>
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

// Reads channels [begin, end) of a subimage's data window as float planes ((end - begin)
// planes of width * height values, row-major). Throws Error naming `path` when the pixels
// cannot be read (a truncated or corrupt file) or the image is deep or volumetric.
std::vector<float> read_planes(OIIO::ImageInput& input, const std::string& path, int subimage,
                               int begin, int end);

// Writes every channel of `image` as a single-part float32 OpenEXR file, under a temporary
// name renamed into place. Throws Error naming `path`.
void write_float_exr(const Image& image, const std::string& path);

}  // namespace phongcl::detail
