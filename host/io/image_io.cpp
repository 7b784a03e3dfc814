// Shaded images (docs/formats.md): float EXR, or 8-bit sRGB PNG/JPEG, through OpenImageIO.

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <new>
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

void check_shape(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 || image.channels.empty() ||
      image.planes.size() != detail::checked_multiply(image.channels.size(), image.pixel_count(),
                                                      path, "the image size")) {
    throw Error(path + ": cannot write a malformed image (" + std::to_string(image.width) + " x " +
                std::to_string(image.height) + ", " + std::to_string(image.channels.size()) +
                " channels, " + std::to_string(image.planes.size()) + " values)");
  }
}

// Encodes an 8-bit image into memory with OpenImageIO, for write_bytes to write. The PNG
// writer reports no failed write and libjpeg's calls exit(1) on one; in memory no write
// fails, and write_bytes checks each of the file's. `path` names the format and the errors.
std::vector<unsigned char> encode_8bit(const std::string& path, const OIIO::ImageSpec& spec,
                                       const void* data) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw Error(path + ": cannot write (" + detail::one_line(OIIO::geterror()) + ")");
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput memory(bytes);
  if (!out->set_ioproxy(&memory) || !out->open(path, spec) ||
      !out->write_image(OIIO::TypeDesc::UINT8, data) || !out->close()) {
    throw Error(path + ": cannot write (" + detail::one_line(out->geterror()) + ")");
  }
  return bytes;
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
  detail::require_output_directory(path);     // before the encoding's time and memory
  const std::vector<unsigned char> bytes = encode_8bit(path, spec, pixels.data());
  detail::write_atomically(path, [&](const std::string& target) {
    detail::write_bytes(path, target, bytes.data(), bytes.size());
  });
}

}  // namespace

namespace detail {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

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

// Rows per strip of `width` pixels of `channels` floats: about 16 MiB (8K frames of 7
// channels: 64 rows), whole OpenEXR blocks, at least one block so that OpenEXR's threads
// decode and encode blocks in parallel, and at most 256.
int strip_rows(std::size_t width, std::size_t channels) {
  const std::size_t row_bytes = std::max<std::size_t>(1, width * channels * sizeof(float));
  const std::size_t block = kExrBlockRows;
  const std::size_t rows = (std::size_t(16) << 20) / row_bytes / block * block;
  return int(std::clamp<std::size_t>(rows, block, 256));
}

int32_t material_index(double value, std::size_t limit, const std::string& path, std::size_t x,
                       std::size_t y) {
  if (std::isnan(value)) return -1;
  const double rounded = std::nearbyint(value);
  if (rounded < 0) return -1;
  if (rounded >= double(limit)) {
    // The value as stored: whole numbers in full, others in %g (never 300 digits).
    char text[32];
    if (rounded < 0x1p53) {
      std::snprintf(text, sizeof text, "%.0f", rounded);
    } else {
      std::snprintf(text, sizeof text, "%g", value);
    }
    throw Error(path + ": pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                ") has material index " + text + ", past the " + std::to_string(limit) +
                " materials a scene may have (max materials)");
  }
  return int32_t(rounded);
}

namespace {

// v.resize(n), the capacity growing at least twofold up to `final_size`, so that planes
// filled strip by strip are copied little; running out of memory is an Error naming `path`.
template <class T>
void grow(std::vector<T>& v, std::size_t n, std::size_t final_size, const std::string& path) {
  try {
    if (n > v.capacity()) v.reserve(std::min(final_size, std::max(n, 2 * v.capacity())));
    v.resize(n);
  } catch (const std::bad_alloc&) {
    throw Error(path + ": out of memory reading its pixels (" +
                std::to_string(std::max(n, final_size) * sizeof(T)) + " bytes asked for)");
  }
}

// read_planes for channels [begin, end), all read as `type` (T: float or uint32_t).
template <class T>
void read_run(OIIO::ImageInput& input, const std::string& path, const OIIO::ImageSpec& spec,
              int subimage, int begin, int end, const PlaneTarget* planes, int first_row,
              int row_count, OIIO::TypeDesc type) {
  const std::size_t width = std::size_t(spec.width);
  const std::size_t count = std::size_t(end - begin);
  const std::size_t final_size = width * std::size_t(row_count);
  // Tiles are read in whole rows of tiles (OpenImageIO's read_tiles wants them aligned).
  const bool tiled = spec.tile_width > 0 && spec.tile_height > 0;
  const int block = tiled ? spec.tile_height : 1;
  const int strip_height = std::max(1, std::min(strip_rows(width, count), row_count));
  std::vector<T> strip;
  for (int first = 0; first < row_count; first += strip_height) {
    const int rows = std::min(strip_height, row_count - first);
    const int y = first_row + first;  // in the data window
    const int y_begin = y / block * block;
    const int y_end = std::min(spec.height, (y + rows + block - 1) / block * block);
    const std::size_t strip_size = width * count * std::size_t(y_end - y_begin);
    grow(strip, strip_size, strip_size, path);
    const bool read =
        tiled ? input.read_tiles(subimage, 0, spec.x, spec.x + spec.width, spec.y + y_begin,
                                 spec.y + y_end, spec.z, spec.z + 1, begin, end, type, strip.data())
              : input.read_scanlines(subimage, 0, spec.y + y_begin, spec.y + y_end, 0, begin, end,
                                     type, strip.data());
    if (!read) throw Error(path + ": cannot read pixels (" + one_line(input.geterror()) + ")");
    const T* pixel = strip.data() + std::size_t(y - y_begin) * width * count;
    const std::size_t offset = std::size_t(first) * width;
    const std::size_t pixels = std::size_t(rows) * width;
    for (std::size_t c = 0; c < count; ++c) {
      if (std::vector<float>* plane = planes[c].values) {
        grow(*plane, offset + pixels, final_size, path);
        for (std::size_t i = 0; i < pixels; ++i) (*plane)[offset + i] = float(pixel[i * count + c]);
      } else {
        std::vector<int32_t>& indices = *planes[c].material_indices;
        grow(indices, offset + pixels, final_size, path);
        for (std::size_t i = 0; i < pixels; ++i) {
          indices[offset + i] =
              material_index(double(pixel[i * count + c]), planes[c].material_limit, path,
                             i % width, std::size_t(y) + i / width);
        }
      }
    }
  }
}

}  // namespace

void read_planes(OIIO::ImageInput& input, const std::string& path, int subimage, int begin, int end,
                 const std::vector<PlaneTarget>& planes, int first_row, int row_count) {
  const OIIO::ImageSpec spec = input.spec(subimage, 0);
  if (spec.deep || spec.depth > 1) throw Error(path + ": deep and volume images are not supported");
  if (spec.width <= 0 || spec.height <= 0 || begin < 0 || end <= begin || end > spec.nchannels ||
      planes.size() != std::size_t(end - begin) || first_row < 0 || row_count < 0 ||
      first_row + row_count > spec.height) {
    throw Error(path + ": invalid image size or channel or row range");
  }
  // A row of tiles is read at once: a tile may not hold more than a strip's worth of pixels.
  if (spec.tile_width > 0 && spec.tile_height > 0 &&
      std::uint64_t(spec.tile_width) * std::uint64_t(spec.tile_height) > (std::uint64_t(1) << 22)) {
    throw Error(path + ": tiles of " + std::to_string(spec.tile_width) + " x " +
                std::to_string(spec.tile_height) +
                " pixels are not supported (at most 4194304 pixels)");
  }
  // The byte counts too, so that OpenImageIO's own arithmetic on them cannot overflow.
  const std::size_t n = checked_multiply(std::size_t(spec.width), std::size_t(spec.height), path,
                                         "the pixel data size");
  checked_multiply(checked_multiply(n, std::size_t(end - begin), path, "the pixel data size"),
                   sizeof(float), path, "the pixel data size");
  // Runs of channels alike: 32-bit integer channels (OpenEXR's UINT) by value, where
  // OpenImageIO would scale them to [0, 1]; the others as float (8- and 16-bit PNG
  // channels so scaled, as they mean).
  const auto integer = [&](int c) {
    const OIIO::TypeDesc format = spec.channelformat(c);
    return format.basetype == OIIO::TypeDesc::UINT32 || format.basetype == OIIO::TypeDesc::INT32;
  };
  try {
    for (int run = begin; run < end;) {
      int run_end = run + 1;
      while (run_end < end && integer(run_end) == integer(run)) ++run_end;
      const PlaneTarget* targets = planes.data() + (run - begin);
      if (integer(run)) {
        read_run<std::uint32_t>(input, path, spec, subimage, run, run_end, targets, first_row,
                                row_count, OIIO::TypeDesc::UINT32);
      } else {
        read_run<float>(input, path, spec, subimage, run, run_end, targets, first_row, row_count,
                        OIIO::TypeDesc::FLOAT);
      }
      run = run_end;
    }
  } catch (const std::bad_alloc&) {  // OpenImageIO's own buffers (grow reports the planes')
    throw Error(path + ": out of memory reading its pixels (" +
                std::to_string(std::size_t(spec.width) * std::size_t(row_count) *
                               std::size_t(end - begin) * sizeof(float)) +
                " bytes for its planes)");
  }
}

void check_exr_output(const std::string& path, const std::string& compression) {
  if (lower_extension(path) != ".exr") throw Error(path + ": expected an .exr file name");
  const char* const compressions[] = {"zip", "piz", "dwaa", "none"};
  if (std::find(std::begin(compressions), std::end(compressions), compression) ==
      std::end(compressions)) {
    throw Error(path + ": unknown compression '" + compression +
                "' (expected zip, piz, dwaa or none)");
  }
  require_output_directory(path);
}

void interleave_rows(const Image& image, int first_row, int rows, float* strip) {
  const std::size_t count = image.channels.size();
  const std::size_t offset = std::size_t(first_row) * std::size_t(image.width);
  const std::size_t pixels = std::size_t(rows) * std::size_t(image.width);
  for (std::size_t c = 0; c < count; ++c) {
    const float* plane = image.plane(c) + offset;
    for (std::size_t i = 0; i < pixels; ++i) strip[i * count + c] = plane[i];
  }
}

void write_float_exr_strips(const std::string& path, int width, int height,
                            const std::vector<std::string>& channels,
                            const std::string& compression, int strip_height,
                            const std::function<void(int, int, float*)>& fill_strip) {
  check_exr_output(path, compression);
  const std::size_t count = channels.size();
  OIIO::ImageSpec spec(width, height, int(count), OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", compression);
  spec.channelnames = channels;
  // Only a channel really named "A" is alpha (the constructor guesses from the count).
  const auto alpha = std::find(channels.begin(), channels.end(), "A");
  spec.alpha_channel = alpha == channels.end() ? -1 : int(alpha - channels.begin());
  // OpenImageIO stamps EXR files with the current time unless DateTime is set; an empty value
  // writes none, so the same image always gives the same bytes (outputs can be compared by hash).
  spec.attribute("DateTime", "");
  write_atomically(path, [&](const std::string& target) {
    auto out = OIIO::ImageOutput::create(path);  // the format from the name's extension
    if (!out) throw Error(path + ": cannot write (" + detail::one_line(OIIO::geterror()) + ")");
    if (!out->open(target, spec)) {
      throw Error(path + ": cannot write (" + detail::one_line(out->geterror()) + ")");
    }
    // Strip by strip: one strip of interleaved pixels at a time.
    strip_height = std::max(1, std::min(strip_height, height));
    std::vector<float> strip(std::size_t(width) * count * std::size_t(strip_height));
    for (int first = 0; first < height; first += strip_height) {
      const int rows = std::min(strip_height, height - first);
      fill_strip(first, rows, strip.data());
      if (!out->write_scanlines(first, first + rows, 0, OIIO::TypeDesc::FLOAT, strip.data())) {
        throw Error(path + ": cannot write (" + detail::one_line(out->geterror()) + ")");
      }
    }
    if (!out->close())
      throw Error(path + ": cannot write (" + detail::one_line(out->geterror()) + ")");
  });
}

void write_float_exr(const Image& image, const std::string& path, const std::string& compression) {
  check_shape(image, path);  // the path and compression: write_float_exr_strips
  write_float_exr_strips(
      path, image.width, image.height, image.channels, compression,
      strip_rows(std::size_t(image.width), image.channels.size()),
      [&](int first, int rows, float* strip) { interleave_rows(image, first, rows, strip); });
}

}  // namespace detail

void save_image(const Image& image, const std::string& path, const SaveOptions& options) {
  const std::string ext = detail::lower_extension(path);
  if (ext == ".exr") return detail::write_float_exr(image, path, options.compression);
  if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") {
    return write_8bit(image, path, options.exposure);
  }
  throw Error(path + ": unsupported output format (use .exr, .png or .jpg)");
}

Image load_image(const std::string& path, const Limits& limits) {
  auto input = detail::open_image(path, limits);
  const OIIO::ImageSpec& spec = input->spec();
  detail::check_image_size(spec.width, spec.height, path, limits);
  // Each channel into a plane of its own, grown as it is read, then one after another.
  std::vector<std::vector<float>> channels(std::size_t(spec.nchannels));
  std::vector<detail::PlaneTarget> planes;
  for (std::vector<float>& channel : channels) planes.push_back({&channel});
  detail::read_planes(*input, path, 0, 0, spec.nchannels, planes, 0, spec.height);
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.channels = spec.channelnames;
  try {
    image.planes.reserve(image.pixel_count() * channels.size());
  } catch (const std::bad_alloc&) {
    throw Error(path + ": out of memory (" +
                std::to_string(image.pixel_count() * channels.size() * sizeof(float)) +
                " bytes asked for)");
  }
  for (std::vector<float>& channel : channels) {
    image.planes.insert(image.planes.end(), channel.begin(), channel.end());
    std::vector<float>().swap(channel);
  }
  return image;
}

}  // namespace phongcl
