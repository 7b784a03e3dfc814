// A check of OpenEXR headers before OpenEXR reads them (see exr_check.hpp for why).
//
// OpenEXR's C++ library (3.1) trusts what a header says: it allocates each attribute at its
// declared size before finding the file too short, reads fixed-size types and channel lists
// by their own rules whatever size the header declares (so its reading and the declared
// sizes part ways on a corrupt header, and later "sizes" are arbitrary bytes), and sizes the
// chunk offset tables from the data window and chunkCount. Each of these lets a 1 KB file make
// it allocate gigabytes. This walk refuses every header where the declared sizes and what
// OpenEXR will read differ, so that the two always agree.

#include "exr_check.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <phongcl/error.hpp>
#include <string>
#include <vector>

namespace phongcl::detail {

namespace {

// Bytes that OpenEXR reads for each fixed-size attribute type.
const std::map<std::string, std::int64_t>& fixed_sizes() {
  static const std::map<std::string, std::int64_t> sizes = {{"box2i", 16},
                                                            {"box2f", 16},
                                                            {"chromaticities", 32},
                                                            {"compression", 1},
                                                            {"deepImageState", 1},
                                                            {"double", 8},
                                                            {"envmap", 1},
                                                            {"float", 4},
                                                            {"int", 4},
                                                            {"keycode", 28},
                                                            {"lineOrder", 1},
                                                            {"m33f", 36},
                                                            {"m33d", 72},
                                                            {"m44f", 64},
                                                            {"m44d", 128},
                                                            {"rational", 8},
                                                            {"tiledesc", 9},
                                                            {"timecode", 8},
                                                            {"v2i", 8},
                                                            {"v2f", 8},
                                                            {"v2d", 16},
                                                            {"v3i", 12},
                                                            {"v3f", 12},
                                                            {"v3d", 24}};
  return sizes;
}

// Scan lines per chunk of each compression method (OpenEXR's numbering).
std::int64_t lines_per_chunk(int compression) {
  switch (compression) {
    case 3:  // ZIP
    case 5:  // PXR24
      return 16;
    case 4:  // PIZ
    case 6:  // B44
    case 7:  // B44A
    case 8:  // DWAA
      return 32;
    case 9:  // DWAB
      return 256;
    default:  // NONE, RLE, ZIPS (and unknown ones, which OpenEXR refuses)
      return 1;
  }
}

// What one header says that sizes OpenEXR's allocations.
struct Part {
  bool has_data_window = false;
  std::int32_t data_window[4] = {0, 0, 0, 0};  // xMin, yMin, xMax, yMax
  int compression = 0;
  std::uint32_t tile_size[2] = {0, 0};  // 0: scan lines
  std::int64_t chunk_count = 0;         // multi-part files only
};

class HeaderWalk {
 public:
  HeaderWalk(const std::string& path, std::ifstream& in, std::int64_t file_size)
      : path_(path), in_(in), file_size_(file_size) {}

  [[noreturn]] void corrupt(const std::string& why) const {
    throw Error(path_ + ": corrupt OpenEXR header (" + why + ")");
  }

  std::int64_t position() const { return std::int64_t(in_.tellg()); }

  // A NUL-terminated name of at most 255 characters (OpenEXR's Name::MAX_LENGTH).
  std::string name() {
    std::string text;
    for (char c; in_.get(c);) {
      if (c == '\0') return text;
      if (text.size() == 255) corrupt("a name longer than 255 characters");
      text += c;
    }
    corrupt("the file ends inside it");
  }

  std::int32_t int32() {
    unsigned char b[4];
    if (!in_.read(reinterpret_cast<char*>(b), 4)) corrupt("the file ends inside it");
    return std::int32_t(std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 |
                        std::uint32_t(b[3]) << 24);
  }

  unsigned char byte() {
    char c = 0;
    if (!in_.get(c)) corrupt("the file ends inside it");
    return static_cast<unsigned char>(c);
  }

  void skip(std::int64_t bytes) { in_.seekg(bytes, std::ios::cur); }

  // Reads one attribute's value of `size` bytes, refusing a value OpenEXR would read as a
  // different number of bytes; records what `part` needs.
  void value(const std::string& attribute, const std::string& type, std::int64_t size, Part& part) {
    const std::int64_t end = position() + size;
    const auto differs = [&](const std::string& what) {
      corrupt("attribute '" + attribute + "' of type " + type + " is " + std::to_string(size) +
              " bytes long but " + what);
    };
    const auto fixed = fixed_sizes().find(type);
    if (fixed != fixed_sizes().end()) {
      if (size != fixed->second) differs("that type is " + std::to_string(fixed->second));
      if (attribute == "dataWindow" && type == "box2i") {
        for (std::int32_t& v : part.data_window) v = int32();
        part.has_data_window = true;
      } else if (attribute == "compression") {
        part.compression = byte();
      } else if (attribute == "tiles" && type == "tiledesc") {
        part.tile_size[0] = std::uint32_t(int32());
        part.tile_size[1] = std::uint32_t(int32());
      } else if (attribute == "chunkCount" && type == "int") {
        part.chunk_count = int32();
        if (part.chunk_count < 0) corrupt("negative chunkCount");
      }
    } else if (type == "chlist") {  // channels until an empty name, each name + 16 bytes
      while (true) {
        if (position() >= end) differs("its channel list does not end inside it");
        const std::string channel = name();
        if (channel.empty()) break;
        if (position() + 16 > end) differs("its channels run past that");
        // OpenImageIO aborts on a pixel type other than UINT (0), HALF (1) and FLOAT (2).
        const std::int32_t pixel_type = int32();
        if (pixel_type < 0 || pixel_type > 2) {
          corrupt("channel '" + channel + "' has the unknown pixel type " +
                  std::to_string(pixel_type));
        }
        skip(12);  // pLinear, 3 reserved bytes, x and y sampling (OpenEXR checks those)
      }
      if (position() != end) differs("its channel list ends before that");
    } else if (type == "stringvector") {  // strings of 4-byte length + bytes, up to `size`
      while (position() < end) {
        if (position() + 4 > end) differs("its strings do not fill it");
        const std::int64_t length = int32();
        if (length < 0 || position() + length > end) differs("a string in it is longer");
        skip(length);
      }
    } else if (type == "preview") {  // width, height, then width * height RGBA bytes
      if (size < 8) differs("a preview is at least 8");
      const std::uint64_t w = std::uint32_t(int32()), h = std::uint32_t(int32());
      if ((size - 8) % 4 != 0 || w * h != std::uint64_t(size - 8) / 4) {  // w * h < 2^64
        differs("its preview image is not");
      }
    } else if (type == "floatvector") {
      if (size % 4 != 0) differs("that is not a whole number of floats");
    }
    // Strings, opaque and unknown types are read as `size` bytes.
    in_.seekg(end);
  }

  // Reads every header; returns the parts they describe.
  std::vector<Part> headers(bool multipart) {
    std::vector<Part> parts(1);
    bool previous_was_end = false;
    while (true) {
      const std::string attribute = name();
      if (attribute.empty()) {  // the end of a header; an empty header ends the list
        if (!multipart) return parts;
        if (previous_was_end) {
          parts.pop_back();  // the empty "header" that ends a multi-part file's list
          return parts;
        }
        previous_was_end = true;
        parts.emplace_back();
        continue;
      }
      previous_was_end = false;
      const std::string type = name();
      const std::int64_t size = int32();
      const std::int64_t left = file_size_ - position();
      if (size < 0 || size > left) {
        corrupt("attribute '" + attribute + "' claims " + std::to_string(size) +
                " bytes, the file has " + std::to_string(left) + " left");
      }
      value(attribute, type, size, parts.back());
    }
  }

 private:
  const std::string& path_;
  std::ifstream& in_;
  std::int64_t file_size_;
};

}  // namespace

void check_image_size(std::int64_t width, std::int64_t height, const std::string& path,
                      const Limits& limits) {
  const std::string size = std::to_string(width) + " x " + std::to_string(height);
  if (width <= 0 || height <= 0) throw Error(path + ": invalid image size " + size);
  if (width > limits.max_width || height > limits.max_height) {
    throw Error(path + ": " + size + " pixels is beyond the limit of " +
                std::to_string(limits.max_width) + " x " + std::to_string(limits.max_height) +
                " (max width x max height)");
  }
  const std::uint64_t pixels = std::uint64_t(width) * std::uint64_t(height);  // < 2^62
  if (pixels > limits.max_pixels) {
    throw Error(path + ": " + size + " is " + std::to_string(pixels) +
                " pixels, more than the limit of " + std::to_string(limits.max_pixels) +
                " (max pixels)");
  }
}

void check_exr_file(const std::string& path, const Limits& limits) {
  std::ifstream in(path, std::ios::binary);
  char start[8];
  if (!in.read(start, sizeof start) || std::memcmp(start, "\x76\x2f\x31\x01", 4) != 0) return;
  std::error_code ec;
  const std::int64_t file_size = std::int64_t(std::filesystem::file_size(path, ec));
  if (ec) return;
  const bool multipart = (static_cast<unsigned char>(start[5]) & 0x10) != 0;  // version bit 12
  HeaderWalk walk(path, in, file_size);
  std::int64_t chunks = 0;  // offsets OpenEXR will allocate, 8 bytes each
  for (const Part& part : walk.headers(multipart)) {
    if (!part.has_data_window) continue;  // OpenEXR refuses the file itself
    const std::int64_t width = std::int64_t(part.data_window[2]) - part.data_window[0] + 1;
    const std::int64_t height = std::int64_t(part.data_window[3]) - part.data_window[1] + 1;
    check_image_size(width, height, path, limits);
    std::int64_t part_chunks =
        (height + lines_per_chunk(part.compression) - 1) / lines_per_chunk(part.compression);
    if (part.tile_size[0] > 0 && part.tile_size[1] > 0) {  // level 0 alone: a lower bound
      part_chunks = ((width + part.tile_size[0] - 1) / part.tile_size[0]) *
                    ((height + part.tile_size[1] - 1) / part.tile_size[1]);
    }
    chunks += std::max(part_chunks, part.chunk_count);
  }
  // Every chunk has an 8-byte offset in the file: more chunks than that cannot be right.
  if (chunks > file_size / 8) {
    throw Error(path + ": corrupt OpenEXR file (its headers describe " + std::to_string(chunks) +
                " chunks, more than a file of " + std::to_string(file_size) + " bytes can hold)");
  }
}

}  // namespace phongcl::detail
