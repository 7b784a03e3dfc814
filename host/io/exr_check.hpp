// Private: checks of an OpenEXR file's headers made before OpenEXR itself reads them.
#pragma once

#include <cstdint>
#include <phongcl/types.hpp>
#include <string>

namespace phongcl::detail {

// Throws Error naming `path` when an image of width x height is not positive or is beyond
// `limits` (max width, max height, max pixels).
void check_image_size(std::int64_t width, std::int64_t height, const std::string& path,
                      const Limits& limits);

// Walks every header of an OpenEXR file and throws Error naming `path` when one is corrupt in
// a way that would make OpenEXR allocate far more than the file holds: an attribute larger than
// the rest of the file, a declared size that differs from what its type reads, or more chunks
// than the file has room for; and when a part's data window is beyond `limits`. Files that are
// not OpenEXR are left alone (their reader reports them).
void check_exr_file(const std::string& path, const Limits& limits);

}  // namespace phongcl::detail
