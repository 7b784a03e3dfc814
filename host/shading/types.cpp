#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <phongcl/error.hpp>
#include <phongcl/types.hpp>
#include <string>

namespace phongcl {

namespace {

// Shortest text that reads back as the same float ("0.05", "-1", "inf", "nan").
std::string format_number(float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string format_triple(const std::array<float, 3>& v) {
  return "[" + format_number(v[0]) + ", " + format_number(v[1]) + ", " + format_number(v[2]) + "]";
}

bool all_finite(const std::array<float, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

bool all_non_negative(const std::array<float, 3>& v) { return v[0] >= 0 && v[1] >= 0 && v[2] >= 0; }

// "<list>[<index>].<key>", or "<key>" without a list: made only for a message, since
// validate_scene runs over every light of every scene loaded and shaded.
std::string value_name(const char* list, std::size_t index, const char* key) {
  return list ? std::string(list) + "[" + std::to_string(index) + "]." + key : std::string(key);
}

// Throws "<where>: <name> must be finite (got ...)" or "... must be >= 0 (got ...)".
void check_triple(const std::array<float, 3>& v, bool non_negative, const std::string& where,
                  const char* list, std::size_t index, const char* key) {
  if (all_finite(v) && (!non_negative || all_non_negative(v))) return;
  const std::string name = value_name(list, index, key);
  if (!all_finite(v)) {
    throw Error(where + ": " + name + " must be finite (got " + format_triple(v) + ")");
  }
  if (non_negative && !all_non_negative(v)) {
    throw Error(where + ": " + name + " must be >= 0 (got " + format_triple(v) + ")");
  }
}

void check_number(float v, const std::string& where, const char* list, std::size_t index,
                  const char* key) {
  if (std::isfinite(v) && v >= 0) return;
  const std::string name = value_name(list, index, key);
  if (!std::isfinite(v)) {
    throw Error(where + ": " + name + " must be finite (got " + format_number(v) + ")");
  }
  if (v < 0) throw Error(where + ": " + name + " must be >= 0 (got " + format_number(v) + ")");
}

}  // namespace

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::reference:
      return "reference";
    case Mode::precise:
      return "precise";
    case Mode::fast:
      return "fast";
  }
  return "unknown";
}

Mode parse_mode(const std::string& name) {
  for (Mode mode : {Mode::reference, Mode::precise, Mode::fast}) {
    if (name == to_string(mode)) return mode;
  }
  throw Error("unknown mode '" + name + "' (expected reference, precise or fast)");
}

const char* to_string(LightType type) {
  switch (type) {
    case LightType::point:
      return "point";
    case LightType::directional:
      return "directional";
    case LightType::spot:
      return "spot";
  }
  return "unknown";
}

LightType parse_light_type(const std::string& name) {
  for (LightType type : {LightType::point, LightType::directional, LightType::spot}) {
    if (name == to_string(type)) return type;
  }
  throw Error("unknown light type '" + name + "' (expected point, directional or spot)");
}

GBuffer::GBuffer(int w, int h) : width(w), height(h) {
  if (width < 0 || height < 0) {
    throw Error("G-buffer size must not be negative (got " + std::to_string(width) + " x " +
                std::to_string(height) + ")");
  }
  const std::size_t n = pixel_count();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  position_x.assign(n, nan);
  position_y.assign(n, nan);
  position_z.assign(n, nan);
  normal_x.assign(n, 0.0f);
  normal_y.assign(n, 0.0f);
  normal_z.assign(n, 0.0f);
}

bool GBuffer::planes_match_size() const {
  const std::size_t count = pixel_count();
  for (const std::vector<float>* plane :
       {&position_x, &position_y, &position_z, &normal_x, &normal_y, &normal_z}) {
    if (plane->size() != count) return false;
  }
  for (const auto& named : colour_passes) {
    const ColourPass& pass = named.second;
    if (pass.r.size() != count || pass.g.size() != count || pass.b.size() != count) return false;
  }
  return material.empty() || material.size() == count;
}

GBuffer GBuffer::rows(int first, int row_count) const {
  if (first < 0 || row_count < 0 || first + row_count > height || !planes_match_size()) {
    throw Error(name + ": rows " + std::to_string(first) + " to " +
                std::to_string(first + row_count) + " are not within the G-buffer's " +
                std::to_string(height) + " rows");
  }
  const std::size_t begin = std::size_t(first) * std::size_t(width);
  const std::size_t end = begin + std::size_t(row_count) * std::size_t(width);
  auto slice = [&](const auto& plane) {
    using Plane = std::decay_t<decltype(plane)>;
    return plane.empty()
               ? Plane{}
               : Plane(plane.begin() + std::ptrdiff_t(begin), plane.begin() + std::ptrdiff_t(end));
  };
  GBuffer band;
  band.width = width;
  band.height = row_count;
  band.name = name;
  band.first_row = first_row + first;
  band.position_x = slice(position_x);
  band.position_y = slice(position_y);
  band.position_z = slice(position_z);
  band.normal_x = slice(normal_x);
  band.normal_y = slice(normal_y);
  band.normal_z = slice(normal_z);
  band.material = slice(material);
  for (const auto& named : colour_passes) {
    band.colour_passes[named.first] = {slice(named.second.r), slice(named.second.g),
                                       slice(named.second.b)};
  }
  return band;
}

void GBuffer::set_pixel(std::size_t index, Vec3 position, Vec3 normal, int32_t material_index) {
  if (index >= pixel_count()) {
    throw Error("G-buffer pixel index " + std::to_string(index) + " is out of range (" +
                std::to_string(pixel_count()) + " pixels)");
  }
  position_x[index] = position[0];
  position_y[index] = position[1];
  position_z[index] = position[2];
  normal_x[index] = normal[0];
  normal_y[index] = normal[1];
  normal_z[index] = normal[2];
  // An empty material plane means material 0 everywhere, so it is only created when needed.
  if (material_index != 0 && material.empty()) material.assign(pixel_count(), 0);
  if (!material.empty()) material[index] = material_index;
}

std::size_t Image::channel_index(const std::string& name) const {
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (channels[i] == name) return i;
  }
  std::string present;
  for (const std::string& channel : channels) present += (present.empty() ? "" : ", ") + channel;
  throw Error("image has no channel '" + name +
              "' (it has: " + (present.empty() ? std::string("none") : present) + ")");
}

void validate_scene(const Scene& scene, const std::string& where) {
  check_triple(scene.observer, false, where, nullptr, 0, "observer");
  check_triple(scene.background, false, where, nullptr, 0, "background");
  if (scene.materials.empty()) {
    throw Error(where + ": materials must contain at least one material");
  }
  for (std::size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& m = scene.materials[i];
    check_triple(m.ambient, true, where, "materials", i, "ambient");
    check_triple(m.diffuse, true, where, "materials", i, "diffuse");
    check_triple(m.specular, true, where, "materials", i, "specular");
    check_number(m.shininess, where, "materials", i, "shininess");
  }
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& light = scene.lights[i];
    check_triple(light.intensity, true, where, "lights", i, "intensity");
    auto fail = [&](const char* key, const std::string& problem) {
      throw Error(where + ": " + value_name("lights", i, key) + " " + problem);
    };
    if (light.type == LightType::directional) {
      if (light.range != 0) fail("range", "is not allowed on a directional light");
      if (light.has_attenuation()) fail("attenuation", "is not allowed on a directional light");
    } else {
      check_triple(light.position, false, where, "lights", i, "position");
      check_number(light.range, where, "lights", i, "range");
      check_triple(light.attenuation, true, where, "lights", i, "attenuation");
      if (light.attenuation[0] == 0 && light.attenuation[1] == 0 && light.attenuation[2] == 0) {
        fail("attenuation", "must not be all 0 (got [0, 0, 0])");
      }
    }
    if (light.type != LightType::point) {
      check_triple(light.direction, false, where, "lights", i, "direction");
      if (light.direction[0] == 0 && light.direction[1] == 0 && light.direction[2] == 0) {
        fail("direction", "must not be zero (got [0, 0, 0])");
      }
    }
    if (light.type == LightType::spot) {
      const float inner = light.inner_cone_angle, outer = light.outer_cone_angle;
      const float half_pi = 1.57079637f;  // pi / 2 rounded up: outer may be exactly pi / 2
      if (!(inner >= 0 && inner <= half_pi)) {
        fail("inner_cone_angle", "must be in [0, pi/2] (got " + format_number(inner) + ")");
      }
      if (!(outer >= 0 && outer <= half_pi)) {
        fail("outer_cone_angle", "must be in [0, pi/2] (got " + format_number(outer) + ")");
      }
      if (!(inner < outer)) {
        fail("outer_cone_angle", "must be greater than inner_cone_angle (got " +
                                     format_number(outer) + " <= " + format_number(inner) + ")");
      }
    }
  }
}

std::vector<std::string> colour_passes_used(const Scene& scene) {
  std::vector<std::string> names;
  for (const Material& m : scene.materials) {
    for (const std::string* pass : {&m.ambient_pass, &m.diffuse_pass, &m.specular_pass}) {
      if (!pass->empty() && std::find(names.begin(), names.end(), *pass) == names.end()) {
        names.push_back(*pass);
      }
    }
  }
  return names;
}

void validate_material_indices(const GBuffer& gbuffer, std::size_t material_count) {
  const std::size_t n = gbuffer.pixel_count();
  // An empty plane is material 0 everywhere: only a scene without materials rejects it.
  const bool implicit_zero = gbuffer.material.empty();
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t index = implicit_zero ? 0 : gbuffer.material[i];
    if (index < 0 || std::size_t(index) < material_count) continue;  // negative: background
    const std::size_t w = std::size_t(gbuffer.width);
    throw Error(gbuffer.name + ": pixel (" + std::to_string(i % w) + ", " +
                std::to_string(i / w + std::size_t(gbuffer.first_row)) + ") has material index " +
                std::to_string(index) + " but the scene has " + std::to_string(material_count) +
                (material_count == 1 ? " material" : " materials"));
  }
}

}  // namespace phongcl
