// Shaded images (docs/formats.md): float EXR, or 8-bit sRGB PNG/JPEG, through OpenImageIO.

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <string>
#include <vector>

#include "atomic_file.hpp"
#include "checked_size.hpp"
#include "exr_check.hpp"
#include "image_file.hpp"

namespace phongcl {

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void check_shape(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 || image.channels.empty() ||
      image.planes.size() != detail::checked_multiply(image.channels.size(), image.pixel_count(),
                                                      path, "the image size")) {
    throw Error(path + ": cannot write a malformed image (" + std::to_string(image.width) + " x " +
                std::to_string(image.height) + ", " + std::to_string(image.channels.size()) +
                " channels, " + std::to_string(image.planes.size()) + " values)");
  }
}

// Creates, opens, fills and closes an OpenImageIO output; `data` is interleaved, `format` its
// type. `path` (the final name) is what error messages name, `temp` is what is written.
void write_oiio(const std::string& path, const std::string& temp, const OIIO::ImageSpec& spec,
                OIIO::TypeDesc format, const void* data) {
  auto out = OIIO::ImageOutput::create(temp);
  if (!out) throw Error(path + ": cannot write (" + detail::one_line(OIIO::geterror()) + ")");
  if (!out->open(temp, spec) || !out->write_image(format, data) || !out->close()) {
    throw Error(path + ": cannot write (" + detail::one_line(out->geterror()) + ")");
  }
}

// IEC 61966-2-1 sRGB encoding (linear segment below 0.0031308, not a plain gamma 2.2).
uint8_t encode_srgb8(float linear) {
  // NaN counts as black; the clamp to [0, 1] happens here, after the exposure.
  const double v = linear > 0 ? std::min(double(linear), 1.0) : 0.0;
  const double encoded = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  return uint8_t(std::lround(encoded * 255));
}

void write_8bit(const Image& image, const std::string& path, float exposure) {
  check_shape(image, path);
  if (!std::isfinite(exposure)) throw Error(path + ": exposure must be finite");
  std::size_t rgb[3];
  try {
    rgb[0] = image.channel_index("R");
    rgb[1] = image.channel_index("G");
    rgb[2] = image.channel_index("B");
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
  const float scale = std::exp2(exposure);
  const std::size_t n = image.pixel_count();
  std::vector<uint8_t> pixels(n * 3);
  for (std::size_t c = 0; c < 3; ++c) {
    const float* plane = image.plane(rgb[c]);
    for (std::size_t i = 0; i < n; ++i) pixels[i * 3 + c] = encode_srgb8(plane[i] * scale);
  }
  OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");  // tags the file (PNG sRGB chunk) as what it is
  detail::write_atomically(path, [&](const std::string& temp) {
    write_oiio(path, temp, spec, OIIO::TypeDesc::UINT8, pixels.data());
  });
}

}  // namespace

namespace detail {

std::unique_ptr<OIIO::ImageInput> open_image(const std::string& path, const Limits& limits,
                                             const std::string& format) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path + ": file does not exist");
  check_exr_file(path, limits);
  if (format.empty()) {
    auto input = OIIO::ImageInput::open(path);
    if (!input) throw Error(path + ": cannot read image (" + one_line(OIIO::geterror()) + ")");
    return input;
  }
  // Only the named reader: ImageInput::open would hand a file that is not of this format to
  // every other reader OpenImageIO has (TIFF, PSD, movies...), each a parser of its own that
  // untrusted bytes could reach.
  auto input = OIIO::ImageInput::create(format);
  if (!input) throw Error(path + ": cannot read image (" + one_line(OIIO::geterror()) + ")");
  OIIO::ImageSpec spec;
  if (!input->open(path, spec)) {
    throw Error(path + ": cannot read image (" + one_line(input->geterror()) + ")");
  }
  return input;
}

std::vector<OIIO::ImageSpec> subimage_specs(OIIO::ImageInput& input) {
  std::vector<OIIO::ImageSpec> specs;
  while (input.seek_subimage(int(specs.size()), 0)) specs.push_back(input.spec());
  input.geterror();  // seeking past the last subimage is not an error worth keeping
  return specs;
}

std::vector<float> read_planes(OIIO::ImageInput& input, const std::string& path, int subimage,
                               int begin, int end) {
  const OIIO::ImageSpec spec = input.spec(subimage, 0);
  if (spec.deep || spec.depth > 1) throw Error(path + ": deep and volume images are not supported");
  if (spec.width <= 0 || spec.height <= 0 || begin < 0 || end <= begin || end > spec.nchannels) {
    throw Error(path + ": invalid image size or channel range");
  }
  const std::size_t n = std::size_t(spec.width) * std::size_t(spec.height);
  const std::size_t count = std::size_t(end - begin);
  // The byte count too, so that OpenImageIO's own arithmetic on it cannot overflow.
  const std::size_t values = checked_multiply(n, count, path, "the pixel data size");
  checked_multiply(values, sizeof(float), path, "the pixel data size");
  std::vector<float> interleaved(values);
  if (!input.read_image(subimage, 0, begin, end, OIIO::TypeDesc::FLOAT, interleaved.data())) {
    throw Error(path + ": cannot read pixels (" + one_line(input.geterror()) + ")");
  }
  std::vector<float> planes(values);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < count; ++c) planes[c * n + i] = interleaved[i * count + c];
  }
  return planes;
}

void write_float_exr(const Image& image, const std::string& path) {
  if (lower_extension(path) != ".exr") throw Error(path + ": expected an .exr file name");
  check_shape(image, path);
  const std::size_t n = image.pixel_count();
  const std::size_t count = image.channels.size();
  std::vector<float> interleaved(n * count);
  for (std::size_t c = 0; c < count; ++c) {
    const float* plane = image.plane(c);
    for (std::size_t i = 0; i < n; ++i) interleaved[i * count + c] = plane[i];
  }
  OIIO::ImageSpec spec(image.width, image.height, int(count), OIIO::TypeDesc::FLOAT);
  spec.channelnames = image.channels;
  // Only a channel really named "A" is alpha (the constructor guesses from the count).
  const auto alpha = std::find(image.channels.begin(), image.channels.end(), "A");
  spec.alpha_channel = alpha == image.channels.end() ? -1 : int(alpha - image.channels.begin());
  // OpenImageIO stamps EXR files with the current time unless DateTime is set; an empty value
  // writes none, so the same image always gives the same bytes (outputs can be compared by hash).
  spec.attribute("DateTime", "");
  write_atomically(path, [&](const std::string& temp) {
    write_oiio(path, temp, spec, OIIO::TypeDesc::FLOAT, interleaved.data());
  });
}

}  // namespace detail

void save_image(const Image& image, const std::string& path, const SaveOptions& options) {
  const std::string ext = lower_extension(path);
  if (ext == ".exr") return detail::write_float_exr(image, path);
  if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") {
    return write_8bit(image, path, options.exposure);
  }
  throw Error(path + ": unsupported output format (use .exr, .png or .jpg)");
}

Image load_image(const std::string& path) {
  auto input = detail::open_image(path, Limits{});
  const OIIO::ImageSpec& spec = input->spec();
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.channels = spec.channelnames;
  image.planes = detail::read_planes(*input, path, 0, 0, spec.nchannels);
  return image;
}

}  // namespace phongcl
