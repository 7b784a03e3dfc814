// G-buffer OpenEXR files (docs/formats.md), read and written through OpenImageIO.

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <string>
#include <utility>
#include <vector>

#include "exr_check.hpp"
#include "image_file.hpp"

namespace phongcl {

namespace {

std::string lower(std::string text) {
  for (char& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// The text after the last '.', or the whole name.
std::string last_component(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  return dot == std::string::npos ? name : name.substr(dot + 1);
}

// Axis named by a channel suffix: x or r -> 0, y or g -> 1, z or b -> 2, otherwise -1.
int axis_of(const std::string& suffix) {
  const std::string s = lower(suffix);
  if (s == "x" || s == "r") return 0;
  if (s == "y" || s == "g") return 1;
  if (s == "z" || s == "b") return 2;
  return -1;
}

// One vector quantity: the channels "<base>.X/Y/Z" of one subimage.
struct Triple {
  int subimage = -1;
  std::string base;                        // as in the file, e.g. "P" or "ViewLayer.Position"
  std::array<int, 3> channel{-1, -1, -1};  // channel index of each axis, -1 when absent

  bool complete() const { return channel[0] >= 0 && channel[1] >= 0 && channel[2] >= 0; }
};

// Finds the first complete triple whose base is `short_name` ("P") or ends in
// ".<long_name>" (Blender multilayer "<layer>.Position"), case-insensitively, searching the
// subimages in order and the channels of each in file order. Throws Error when there is none,
// naming the missing axes when only part of a triple is present.
Triple find_triple(const std::vector<OIIO::ImageSpec>& specs, const std::string& path,
                   const std::string& what, const std::string& short_name,
                   const std::string& long_name) {
  std::vector<Triple> found;  // in order of first appearance
  for (int s = 0; s < int(specs.size()); ++s) {
    const std::vector<std::string>& names = specs[std::size_t(s)].channelnames;
    for (int c = 0; c < int(names.size()); ++c) {
      const std::string& name = names[std::size_t(c)];
      const std::size_t dot = name.rfind('.');
      if (dot == std::string::npos) continue;
      const std::string base = name.substr(0, dot);
      const std::string base_lower = lower(base);
      const int axis = axis_of(name.substr(dot + 1));
      const bool matches =
          base_lower == lower(short_name) || lower(last_component(base)) == lower(long_name);
      if (axis < 0 || !matches) continue;
      auto it = std::find_if(found.begin(), found.end(), [&](const Triple& t) {
        return t.subimage == s && lower(t.base) == base_lower;
      });
      if (it == found.end()) it = found.insert(found.end(), Triple{s, base, {-1, -1, -1}});
      if (it->channel[std::size_t(axis)] < 0) it->channel[std::size_t(axis)] = c;  // first wins
    }
  }
  for (const Triple& t : found) {
    if (t.complete()) return t;
  }
  if (found.empty()) {
    throw Error(path + ": no " + what + " channels (expected " + short_name + ".X/" + short_name +
                ".Y/" + short_name + ".Z or <layer>." + long_name + ".X/Y/Z)");
  }
  std::string missing;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    if (found[0].channel[axis] >= 0) continue;
    missing += std::string(missing.empty() ? "" : ", ") + "XYZ"[axis];
  }
  throw Error(path + ": incomplete " + what + " channels '" + found[0].base + ".*' (no " + missing +
              " channel)");
}

// A channel to read into a G-buffer plane.
struct Source {
  int subimage;
  int channel;
  detail::PlaneTarget plane;
};

}  // namespace

std::pair<int, int> gbuffer_size(const std::string& path, const Limits& limits) {
  auto input = detail::open_image(path, limits, "openexr");
  const std::vector<OIIO::ImageSpec> specs = detail::subimage_specs(*input);
  const Triple position = find_triple(specs, path, "position", "P", "Position");
  const OIIO::ImageSpec& spec = specs[std::size_t(position.subimage)];
  detail::check_image_size(spec.width, spec.height, path, limits);
  return {spec.width, spec.height};
}

GBuffer load_gbuffer(const std::string& path, const Limits& limits,
                     const std::vector<std::string>& colour_passes) {
  return load_gbuffer_rows(path, 0, -1, limits, colour_passes);
}

GBuffer load_gbuffer(const std::string& path, const Scene& scene, const Limits& limits) {
  return load_gbuffer(path, limits, colour_passes_used(scene));
}

GBuffer load_gbuffer_rows(const std::string& path, int first_row, int row_count,
                          const Limits& limits, const std::vector<std::string>& colour_passes) {
  auto input =
      detail::open_image(path, limits, "openexr");  // docs/formats.md: G-buffers are OpenEXR
  const std::vector<OIIO::ImageSpec> specs = detail::subimage_specs(*input);
  const Triple position = find_triple(specs, path, "position", "P", "Position");
  const Triple normal = find_triple(specs, path, "normal", "N", "Normal");

  // Optional material: the first channel named "material" or "<layer>.material", else
  // Blender's material pass index "<layer>.IndexMA.X" (or "IndexMA.X", "IndexMA").
  int material_subimage = -1, material_channel = -1;
  auto find_material = [&](auto matches) {
    for (int s = 0; s < int(specs.size()) && material_subimage < 0; ++s) {
      const std::vector<std::string>& names = specs[std::size_t(s)].channelnames;
      for (int c = 0; c < int(names.size()); ++c) {
        if (matches(lower(names[std::size_t(c)]))) {
          material_subimage = s;
          material_channel = c;
          break;
        }
      }
    }
  };
  find_material([](const std::string& name) { return last_component(name) == "material"; });
  find_material([](const std::string& name) {
    const std::size_t dot = name.rfind('.');
    const std::string base = dot == std::string::npos ? name : name.substr(0, dot);
    const std::string suffix = dot == std::string::npos ? "x" : name.substr(dot + 1);
    return last_component(base) == "indexma" && (suffix == "x" || dot == std::string::npos);
  });

  std::vector<Triple> passes;
  for (const std::string& pass : colour_passes) {
    try {
      passes.push_back(find_triple(specs, path, "colour pass", pass, pass));
    } catch (const Error&) {
      bool partial = false;  // some of its channels: find_triple's message says which
      for (const OIIO::ImageSpec& spec : specs) {
        for (const std::string& name : spec.channelnames) {
          const std::size_t dot = name.rfind('.');
          partial = partial || (dot != std::string::npos &&
                                lower(last_component(name.substr(0, dot))) == lower(pass));
        }
      }
      if (partial) throw;
      throw Error(path + ": no colour pass '" + pass + "' (channels " + pass +
                  ".R/G/B or <layer>." + pass + ".R/G/B), which the scene's materials name");
    }
  }

  // The G-buffer covers the data window (spec.width x spec.height, pixel (0, 0) at its top-left
  // corner): that is where the renderer wrote data. The display window only frames the image for
  // viewers; for the usual Blender output both are the same.
  const OIIO::ImageSpec& main_spec = specs[std::size_t(position.subimage)];
  // Every part read has this size (checked below).
  detail::check_image_size(main_spec.width, main_spec.height, path, limits);
  row_count = detail::rows_within(path, first_row, row_count, main_spec.height);
  GBuffer gbuffer;
  gbuffer.name = path;
  gbuffer.width = main_spec.width;
  gbuffer.height = row_count;
  gbuffer.first_row = first_row;
  // The planes grow as the file's rows are read into them: the G-buffer's memory is its
  // planes and one strip of the file's pixels (detail::read_planes).
  const std::size_t n = gbuffer.pixel_count(), n_width = std::size_t(gbuffer.width);
  std::vector<Source> sources;
  auto add = [&](int subimage, int channel, std::vector<float>& plane) {
    sources.push_back({subimage, channel, {&plane}});
  };
  for (std::size_t axis = 0; axis < 3; ++axis) {
    std::vector<float>* p[3] = {&gbuffer.position_x, &gbuffer.position_y, &gbuffer.position_z};
    std::vector<float>* nrm[3] = {&gbuffer.normal_x, &gbuffer.normal_y, &gbuffer.normal_z};
    add(position.subimage, position.channel[axis], *p[axis]);
    add(normal.subimage, normal.channel[axis], *nrm[axis]);
  }
  if (material_subimage >= 0) {
    sources.push_back(
        {material_subimage, material_channel, {nullptr, &gbuffer.material, limits.max_materials}});
  }
  for (std::size_t k = 0; k < passes.size(); ++k) {
    GBuffer::ColourPass& planes = gbuffer.colour_passes[colour_passes[k]];
    std::vector<float>* rgb[3] = {&planes.r, &planes.g, &planes.b};
    for (std::size_t axis = 0; axis < 3; ++axis)
      add(passes[k].subimage, passes[k].channel[axis], *rgb[axis]);
  }

  // Read each run of adjacent needed channels at once: one pass over the file for the usual
  // layout, and never the channels between (a file may have many). A channel two sources
  // share (a pass named like another quantity) is read once and copied.
  std::sort(sources.begin(), sources.end(), [](const Source& a, const Source& b) {
    return std::make_pair(a.subimage, a.channel) < std::make_pair(b.subimage, b.channel);
  });
  for (std::size_t first = 0, last = 0; first < sources.size(); first = last) {
    const int s = sources[first].subimage;
    last = first + 1;
    while (last < sources.size() && sources[last].subimage == s &&
           sources[last].channel <= sources[last - 1].channel + 1) {
      ++last;
    }
    const OIIO::ImageSpec& spec = specs[std::size_t(s)];
    if (spec.width != main_spec.width || spec.height != main_spec.height) {
      throw Error(path + ": the G-buffer channels are in parts of different sizes (" +
                  std::to_string(main_spec.width) + " x " + std::to_string(main_spec.height) +
                  " and " + std::to_string(spec.width) + " x " + std::to_string(spec.height) + ")");
    }
    const int begin = sources[first].channel;
    std::vector<detail::PlaneTarget> planes;  // one per channel of the run
    for (std::size_t i = first; i < last; ++i) {
      if (i == first || sources[i].channel != sources[i - 1].channel)
        planes.push_back(sources[i].plane);
    }
    detail::read_planes(*input, path, s, begin, sources[last - 1].channel + 1, planes, first_row,
                        row_count);
    for (std::size_t i = first + 1; i < last; ++i) {
      if (sources[i].channel != sources[i - 1].channel) continue;
      // The same channel as the source before: read there as floats or as indices.
      const detail::PlaneTarget from = sources[i - 1].plane, to = sources[i].plane;
      if (to.values) {
        to.values->resize(n);
      } else {
        to.material_indices->resize(n);
      }
      for (std::size_t k = 0; k < n; ++k) {
        const float value = from.values ? (*from.values)[k] : float((*from.material_indices)[k]);
        if (to.values) {
          (*to.values)[k] = value;
        } else {
          (*to.material_indices)[k] = detail::material_index(
              value, to.material_limit, path, k % n_width, std::size_t(first_row) + k / n_width);
        }
      }
    }
  }

  // All zero is what an empty plane means; keeping it empty makes save/load round trips exact.
  if (std::all_of(gbuffer.material.begin(), gbuffer.material.end(),
                  [](int32_t m) { return m == 0; })) {
    std::vector<int32_t>().swap(gbuffer.material);  // and its memory: clear() would keep it
  }
  return gbuffer;
}

void save_gbuffer(const GBuffer& gbuffer, const std::string& path) {
  const std::size_t n = gbuffer.pixel_count();
  const std::vector<float>* planes[6] = {&gbuffer.position_x, &gbuffer.position_y,
                                         &gbuffer.position_z, &gbuffer.normal_x,
                                         &gbuffer.normal_y,   &gbuffer.normal_z};
  if (!gbuffer.planes_match_size()) {
    throw Error(path + ": cannot write a G-buffer whose planes are not " +
                std::to_string(gbuffer.width) + " x " + std::to_string(gbuffer.height) + " long");
  }

  Image image;
  image.width = gbuffer.width;
  image.height = gbuffer.height;
  image.channels = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material"};
  image.planes.reserve(n * image.channels.size());
  for (const std::vector<float>* plane : planes) {
    image.planes.insert(image.planes.end(), plane->begin(), plane->end());
  }
  if (gbuffer.material.empty()) {
    image.planes.resize(n * image.channels.size(), 0.0f);
  } else {
    for (int32_t index : gbuffer.material) image.planes.push_back(float(index));
  }
  for (const auto& [pass, pass_planes] : gbuffer.colour_passes) {
    for (const char* channel : {".R", ".G", ".B"}) image.channels.push_back(pass + channel);
    for (const std::vector<float>* plane : {&pass_planes.r, &pass_planes.g, &pass_planes.b}) {
      image.planes.insert(image.planes.end(), plane->begin(), plane->end());
    }
  }
  detail::write_float_exr(image, path);
}

}  // namespace phongcl
