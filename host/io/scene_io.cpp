// Scene JSON (docs/formats.md), read and written with nlohmann-json.

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <set>
#include <string>
#include <utility>

#include "atomic_file.hpp"
#include "image_file.hpp"

namespace phongcl {

namespace {

using nlohmann::json;

// Reads a parsed scene document. Every error is "<where>: <problem>", where the problem names
// the JSON path of the offending value ("materials[0].diffuse").
class SceneReader {
 public:
  SceneReader(std::string where, const Limits& limits)
      : where_(std::move(where)), limits_(limits) {}

  Scene read(const json& root) const {
    if (!root.is_object()) fail("the top level must be an object (got " + type_of(root) + ")");
    check_keys(root, "", {"observer", "background", "materials", "lights"});

    Scene scene;
    scene.observer = triple(required(root, "", "observer"), "observer");
    if (root.contains("background")) scene.background = triple(root["background"], "background");

    const json& materials = required(root, "", "materials");
    if (!materials.is_array()) fail("materials must be an array (got " + type_of(materials) + ")");
    check_count(materials.size(), limits_.max_materials, "materials", "max materials");
    for (std::size_t i = 0; i < materials.size(); ++i) {
      scene.materials.push_back(material(materials[i], "materials[" + std::to_string(i) + "]"));
    }

    const json& lights = required(root, "", "lights");
    if (!lights.is_array()) fail("lights must be an array (got " + type_of(lights) + ")");
    check_count(lights.size(), limits_.max_lights, "lights", "max lights");
    for (std::size_t i = 0; i < lights.size(); ++i) {
      scene.lights.push_back(light(lights[i], "lights[" + std::to_string(i) + "]"));
    }

    // Domain checks (finite, non-negative, at least one material) live in one place.
    validate_scene(scene, where_);
    return scene;
  }

 private:
  std::string where_;
  Limits limits_;

  [[noreturn]] void fail(const std::string& problem) const { throw Error(where_ + ": " + problem); }

  void check_count(std::size_t count, std::size_t limit, const char* what,
                   const char* limit_name) const {
    if (count <= limit) return;
    fail(std::string(what) + ": " + std::to_string(count) + " is more than the limit of " +
         std::to_string(limit) + " (" + limit_name + ")");
  }

  static std::string type_of(const json& value) {
    // nlohmann writes NaN and infinities as null, so say so when a number turns up null.
    return value.is_null() ? "null; NaN and Infinity are not valid JSON" : value.type_name();
  }

  static std::string describe(const std::string& path) {
    return path.empty() ? "the top-level object" : path;
  }

  void check_keys(const json& object, const std::string& path,
                  std::initializer_list<const char*> allowed) const {
    for (const auto& item : object.items()) {
      if (std::find(allowed.begin(), allowed.end(), item.key()) != allowed.end()) continue;
      std::string expected;
      for (const char* key : allowed) expected += (expected.empty() ? "" : ", ") + std::string(key);
      fail("unknown key '" + item.key() + "' in " + describe(path) + " (expected " + expected +
           ")");
    }
  }

  const json& required(const json& object, const std::string& path, const char* key) const {
    const auto it = object.find(key);
    if (it == object.end()) {
      fail("missing required key '" + std::string(key) + "' in " + describe(path));
    }
    return *it;
  }

  float number(const json& value, const std::string& path) const {
    if (!value.is_number()) fail(path + " must be a number (got " + type_of(value) + ")");
    // Out-of-range values become infinite here and are rejected by validate_scene.
    return static_cast<float>(value.get<double>());
  }

  std::array<float, 3> triple(const json& value, const std::string& path) const {
    if (!value.is_array() || value.size() != 3) {
      const std::string got =
          value.is_array() ? "an array of " + std::to_string(value.size()) : type_of(value);
      fail(path + " must be an array of 3 numbers (got " + got + ")");
    }
    std::array<float, 3> result{};
    for (std::size_t i = 0; i < 3; ++i) {
      result[i] = number(value[i], path + "[" + std::to_string(i) + "]");
    }
    return result;
  }

  Material material(const json& value, const std::string& path) const {
    if (!value.is_object()) fail(path + " must be an object (got " + type_of(value) + ")");
    check_keys(value, path,
               {"name", "ambient", "diffuse", "specular", "shininess", "ambient_pass",
                "diffuse_pass", "specular_pass"});
    Material m;
    if (value.contains("name")) m.name = text(value["name"], path + ".name");
    if (value.contains("ambient_pass")) m.ambient_pass = pass_name(value, path, "ambient_pass");
    if (value.contains("diffuse_pass")) m.diffuse_pass = pass_name(value, path, "diffuse_pass");
    if (value.contains("specular_pass")) m.specular_pass = pass_name(value, path, "specular_pass");
    m.ambient = triple(required(value, path, "ambient"), path + ".ambient");
    m.diffuse = triple(required(value, path, "diffuse"), path + ".diffuse");
    m.specular = triple(required(value, path, "specular"), path + ".specular");
    m.shininess = number(required(value, path, "shininess"), path + ".shininess");
    return m;
  }

  std::string text(const json& value, const std::string& path) const {
    if (!value.is_string()) fail(path + " must be a string (got " + type_of(value) + ")");
    return value.get<std::string>();
  }

  std::string pass_name(const json& material, const std::string& path, const char* key) const {
    std::string name = text(material[key], path + "." + key);
    if (name.empty()) fail(path + "." + key + " must name a colour pass (got \"\")");
    return name;
  }

  Light light(const json& value, const std::string& path) const {
    if (!value.is_object()) fail(path + " must be an object (got " + type_of(value) + ")");
    Light l;
    if (value.contains("type")) {
      const std::string type = text(value["type"], path + ".type");
      try {
        l.type = parse_light_type(type);
      } catch (const Error&) {
        fail(path + ".type must be \"point\", \"directional\" or \"spot\" (got \"" + type + "\")");
      }
    }
    // Keys that belong to another type are refused by name, like typos.
    const char* type_name = to_string(l.type);
    const std::vector<const char*> not_for_type =
        l.type == LightType::directional
            ? std::vector<const char*>{"position", "range", "attenuation", "inner_cone_angle",
                                       "outer_cone_angle"}
        : l.type == LightType::point
            ? std::vector<const char*>{"direction", "inner_cone_angle", "outer_cone_angle"}
            : std::vector<const char*>{};
    for (const char* key : not_for_type) {
      if (value.contains(key)) {
        fail(path + "." + key + " is not allowed on a " + type_name + " light");
      }
    }
    check_keys(value, path,
               {"type", "position", "direction", "intensity", "range", "attenuation",
                "inner_cone_angle", "outer_cone_angle"});
    if (l.type != LightType::directional) {
      l.position = triple(required(value, path, "position"), path + ".position");
    }
    if (l.type != LightType::point) {
      l.direction = triple(required(value, path, "direction"), path + ".direction");
    }
    l.intensity = triple(required(value, path, "intensity"), path + ".intensity");
    if (value.contains("range")) l.range = number(value["range"], path + ".range");
    if (value.contains("attenuation")) {
      l.attenuation = triple(value["attenuation"], path + ".attenuation");
    }
    if (value.contains("inner_cone_angle")) {
      l.inner_cone_angle = number(value["inner_cone_angle"], path + ".inner_cone_angle");
    }
    if (value.contains("outer_cone_angle")) {
      l.outer_cone_angle = number(value["outer_cone_angle"], path + ".outer_cone_angle");
    }
    return l;
  }
};

// A float as the double with the same shortest decimal text, so that 0.05f is written as
// 0.05 and not as 0.05000000074505806, and reads back as the same float.
double exact_text(float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::strtod(std::string(buffer, result.ptr).c_str(), nullptr);
}

nlohmann::ordered_json to_json(const std::array<float, 3>& v) {
  return nlohmann::ordered_json::array({exact_text(v[0]), exact_text(v[1]), exact_text(v[2])});
}

// Refuses a scene text of `bytes` bytes beyond the limit, before it is read further or parsed.
void check_scene_bytes(std::size_t bytes, const std::string& where, const Limits& limits) {
  if (bytes <= limits.max_scene_bytes) return;
  throw Error(where + ": the scene is more than " + std::to_string(limits.max_scene_bytes) +
              " bytes long (max scene bytes)");
}

}  // namespace

Scene parse_scene(const std::string& json_text, const std::string& where, const Limits& limits) {
  check_scene_bytes(json_text.size(), where, limits);
  json root;
  // JSON allows a key twice in one object and parsers differ on which one wins
  // (nlohmann keeps the last): refused, like an unknown key, so no value is lost silently.
  std::vector<std::set<std::string>> open_objects;
  std::string duplicate;
  const json::parser_callback_t find_duplicates = [&](int, json::parse_event_t event,
                                                      json& parsed) {
    if (event == json::parse_event_t::object_start) open_objects.emplace_back();
    if (event == json::parse_event_t::object_end) open_objects.pop_back();
    if (event == json::parse_event_t::key && !open_objects.back().insert(parsed).second &&
        duplicate.empty()) {
      duplicate = parsed.get<std::string>();
    }
    return true;
  };
  try {
    root = json::parse(json_text, find_duplicates);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
    // Drop the "[json.exception.parse_error.101] " prefix, which means nothing to a user.
    std::string message = e.what();
    message.erase(0, message.find("] ") == std::string::npos ? 0 : message.find("] ") + 2);
    throw Error(where + ": not valid JSON: " + detail::one_line(message));
  }
  if (!duplicate.empty()) {
    throw Error(where + ": key '" + duplicate + "' is given twice in one object");
  }
  return SceneReader(where, limits).read(root);
}

Scene load_scene(const std::string& path, const Limits& limits) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(path + ": is a directory, not a file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec) check_scene_bytes(std::size_t(size), path, limits);  // before reading a byte
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open (" + std::strerror(errno) + ")");
  // Read in chunks up to the limit: a pipe or device has no size to check beforehand.
  std::string text;
  std::array<char, 1 << 16> chunk;
  while (in.read(chunk.data(), std::streamsize(chunk.size())) || in.gcount() > 0) {
    text.append(chunk.data(), std::size_t(in.gcount()));
    check_scene_bytes(text.size(), path, limits);
  }
  if (in.bad()) throw Error(path + ": cannot read (" + std::strerror(errno) + ")");
  return parse_scene(text, path, limits);
}

void save_scene(const Scene& scene, const std::string& path) {
  // NaN cannot be written as JSON, and an invalid scene would not load back.
  validate_scene(scene, path);

  // ordered_json keeps the keys in the order of docs/formats.md.
  nlohmann::ordered_json root;
  root["observer"] = to_json(scene.observer);
  root["background"] = to_json(scene.background);
  root["materials"] = nlohmann::ordered_json::array();
  for (const Material& m : scene.materials) {
    nlohmann::ordered_json item;
    if (!m.name.empty()) item["name"] = m.name;
    item["ambient"] = to_json(m.ambient);
    item["diffuse"] = to_json(m.diffuse);
    item["specular"] = to_json(m.specular);
    item["shininess"] = exact_text(m.shininess);
    if (!m.ambient_pass.empty()) item["ambient_pass"] = m.ambient_pass;
    if (!m.diffuse_pass.empty()) item["diffuse_pass"] = m.diffuse_pass;
    if (!m.specular_pass.empty()) item["specular_pass"] = m.specular_pass;
    root["materials"].push_back(item);
  }
  root["lights"] = nlohmann::ordered_json::array();
  for (const Light& l : scene.lights) {
    nlohmann::ordered_json item;
    if (l.type == LightType::directional) {
      item["type"] = to_string(l.type);
      item["direction"] = to_json(l.direction);
    } else {
      if (l.type == LightType::spot) item["type"] = to_string(l.type);
      item["position"] = to_json(l.position);
      if (l.type == LightType::spot) {
        item["direction"] = to_json(l.direction);
        item["inner_cone_angle"] = exact_text(l.inner_cone_angle);
        item["outer_cone_angle"] = exact_text(l.outer_cone_angle);
      }
    }
    item["intensity"] = to_json(l.intensity);
    if (l.type != LightType::directional) {
      if (l.range != 0) item["range"] = exact_text(l.range);
      if (l.has_attenuation()) item["attenuation"] = to_json(l.attenuation);
    }
    root["lights"].push_back(item);
  }

  const std::string text = root.dump(2) + "\n";
  detail::write_atomically(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  });
}

}  // namespace phongcl
