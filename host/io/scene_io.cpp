// Scene JSON (docs/formats.md): read in one pass with simdjson's On Demand parser, so that a
// file of a million lights loads at the speed of the disk (docs/benchmarks.md), and written
// as text directly. nlohmann-json words the reason when a text is not JSON.

#include <simdjson.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <nlohmann/json.hpp>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "atomic_file.hpp"
#include "image_file.hpp"

namespace phongcl {

namespace {

namespace od = simdjson::ondemand;

// Where a value is, for messages: "observer", "materials[3].diffuse", "lights[0].position[1]";
// "" is the top-level object. Made into text only when a message needs it.
struct Place {
  const char* list = nullptr;  // "materials" or "lights", element `index` of it
  std::size_t index = 0;
  const char* key = nullptr;
  int element = -1;  // of a triple

  Place with_key(const char* name) const {
    Place place = *this;
    place.key = name;
    return place;
  }
  Place with_element(int i) const {
    Place place = *this;
    place.element = i;
    return place;
  }
  std::string text() const {
    std::string text = list ? std::string(list) + "[" + std::to_string(index) + "]" : "";
    if (key) text += (text.empty() ? "" : ".") + std::string(key);
    if (element >= 0) text += "[" + std::to_string(element) + "]";
    return text;
  }
};

// The keys one object may hold, each at most once: JSON allows a key twice and parsers
// differ on which one wins, so a repeated key is refused like an unknown one and no value
// is lost silently. Every object of a scene is read through one, so this holds at any depth.
class Keys {
 public:
  template <std::size_t N>
  Keys(Place place, const std::string_view (&allowed)[N])
      : place_(place), allowed_(allowed), count_(N) {}

  const Place& place() const { return place_; }
  bool seen(std::size_t key) const { return (seen_ >> key) & 1u; }
  const char* name(std::size_t key) const { return allowed_[key].data(); }
  std::string where() const {
    return place_.text().empty() ? "the top-level object" : place_.text();
  }

  // The index in `allowed` of `key`, marked as seen; `problem` set when it is unknown or
  // seen before.
  std::size_t take(std::string_view key, std::string& problem) {
    for (std::size_t index = 0; index < count_; ++index) {
      if (key != allowed_[index]) continue;
      if (seen(index)) problem = "key '" + std::string(key) + "' is given twice in one object";
      seen_ |= 1u << index;
      return index;
    }
    std::string expected;
    for (std::size_t index = 0; index < count_; ++index) {
      expected += (index == 0 ? "" : ", ") + std::string(allowed_[index]);
    }
    problem =
        "unknown key '" + std::string(key) + "' in " + where() + " (expected " + expected + ")";
    return count_;
  }

 private:
  Place place_;
  const std::string_view* allowed_;
  std::size_t count_;
  unsigned seen_ = 0;
};

// Each object's keys, in the order of the enum after it.
constexpr std::string_view kTopKeys[] = {"observer", "background", "materials", "lights"};
constexpr std::string_view kMaterialKeys[] = {"name",         "ambient",      "diffuse",
                                              "specular",     "shininess",    "ambient_pass",
                                              "diffuse_pass", "specular_pass"};
constexpr std::string_view kLightKeys[] = {
    "type",  "position",    "direction",        "intensity",
    "range", "attenuation", "inner_cone_angle", "outer_cone_angle"};

// nlohmann-json reads nothing into memory here: it only finds where and why a text is not
// JSON, in the words phongcl's messages have always used.
class JsonComplaint : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::string reason;

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t, const std::string&,
                   const nlohmann::detail::exception& error) override {
    // Drop the "[json.exception.parse_error.101] " prefix, which means nothing to a user.
    reason = error.what();
    const std::size_t prefix = reason.find("] ");
    reason.erase(0, prefix == std::string::npos ? 0 : prefix + 2);
    return false;
  }
};

// Why `text` is not JSON, in nlohmann-json's words; "" if it is JSON.
std::string why_not_json(std::string_view text) {
  JsonComplaint complaint;
  nlohmann::json::sax_parse(text.begin(), text.end(), &complaint);
  return complaint.reason;
}

// Whether the first `length` bytes of `text` (padded for simdjson) are JSON: simdjson's DOM
// parser checks them all quickly; nlohmann-json, which reads integers beyond 64 bits as
// numbers, has the last word on what that refuses.
bool is_json(const std::string& text, std::size_t length) {
  simdjson::dom::parser parser;
  return parser.parse(text.data(), length, false).error() == simdjson::SUCCESS ||
         why_not_json(std::string_view(text.data(), length)).empty();
}

enum TopKey : std::size_t { kObserver, kBackground, kMaterials, kLights };
enum MaterialKey : std::size_t {
  kName,
  kAmbient,
  kDiffuse,
  kSpecular,
  kShininess,
  kAmbientPass,
  kDiffusePass,
  kSpecularPass
};
enum LightKey : std::size_t {
  kType,
  kPosition,
  kDirection,
  kIntensity,
  kRange,
  kAttenuation,
  kInnerCone,
  kOuterCone
};

// Reads a scene document as it goes, in one pass. Every error is "<where>: <problem>", where
// the problem names the JSON path of the offending value ("materials[0].diffuse"). A text that
// is not JSON is refused as such (simdjson throws simdjson_error, which parse_text words),
// whatever else is wrong with it; a limit is refused as soon as it is known to be passed;
// otherwise the first problem met in the text is the one reported, and what needs a whole
// object (a missing key, a key that belongs to another light type) is checked at its end.
class SceneReader {
 public:
  SceneReader(std::string where, const Limits& limits, const std::string& text, std::size_t length)
      : where_(std::move(where)), limits_(limits), text_(text), length_(length) {}

  Scene read(od::document& root) const {
    if (kind(root) != od::json_type::object) {
      fail("the top level must be an object (got " + type_of(root) + ")");
    }
    Keys keys({}, kTopKeys);
    Scene scene;
    od::object object = root.get_object();
    for (od::field field : object) {
      const std::size_t key = take(keys, field);
      od::value value = field.value();
      switch (key) {
        case kObserver:
          scene.observer = triple(value, keys.place().with_key("observer"));
          break;
        case kBackground:
          scene.background = triple(value, keys.place().with_key("background"));
          break;
        case kMaterials:
          list(value, "materials", limits_.max_materials, "max materials", scene.materials,
               &SceneReader::material);
          break;
        default:
          list(value, "lights", limits_.max_lights, "max lights", scene.lights,
               &SceneReader::light);
      }
    }
    require(keys, {kObserver, kMaterials, kLights});
    // After the top-level object, white space alone.
    if (root.current_location().error() != simdjson::OUT_OF_BOUNDS) {
      throw simdjson::simdjson_error(simdjson::TRAILING_CONTENT);
    }
    // Domain checks (finite, non-negative, at least one material) live in one place.
    try {
      validate_scene(scene, where_);
    } catch (const Error& error) {
      fail(error.what(), false);
    }
    return scene;
  }

 private:
  std::string where_;
  Limits limits_;
  const std::string& text_;  // padded, as parse_text makes it
  std::size_t length_;

  // A text that is not JSON is refused as such, whatever else is wrong with it, as it always
  // was; so before naming a problem, all of the text is checked (here only, off the fast path).
  [[noreturn]] void fail(const std::string& problem, bool add_where = true) const {
    if (!is_json(text_, length_)) throw simdjson::simdjson_error(simdjson::TAPE_ERROR);
    throw Error(add_where ? where_ + ": " + problem : problem);
  }

  std::size_t take(Keys& keys, od::field& field) const {
    std::string problem;
    const std::size_t index = keys.take(std::string_view(field.unescaped_key()), problem);
    if (!problem.empty()) fail(problem);
    return index;
  }

  template <class Value>
  static od::json_type kind(Value& value) {
    return value.type();
  }

  void require(const Keys& keys, std::initializer_list<std::size_t> required) const {
    for (std::size_t key : required) {
      if (keys.seen(key)) continue;
      fail("missing required key '" + std::string(keys.name(key)) + "' in " + keys.where());
    }
  }

  // nlohmann-json's name of a value's type, the one the messages have always used. A scalar
  // is read first, so that a broken literal ("nul") is reported as not JSON.
  template <class Value>
  static std::string type_of(Value& value) {
    switch (kind(value)) {
      case od::json_type::array:
        return "array";
      case od::json_type::object:
        return "object";
      case od::json_type::number:
        static_cast<void>(double(value.get_double()));
        return "number";
      case od::json_type::string:
        static_cast<void>(std::string_view(value.get_string()));
        return "string";
      case od::json_type::boolean:
        static_cast<void>(bool(value.get_bool()));
        return "boolean";
      default:
        if (!bool(value.is_null())) throw simdjson::simdjson_error(simdjson::INCORRECT_TYPE);
        // nlohmann writes NaN and infinities as null, so say so when a number turns up null.
        return "null; NaN and Infinity are not valid JSON";
    }
  }

  // A limit is refused at once, without reading the rest of the text.
  void check_count(std::size_t count, std::size_t limit, const char* what,
                   const char* limit_name) const {
    if (count <= limit) return;
    throw Error(where_ + ": " + std::string(what) + ": " + std::to_string(count) +
                " is more than the limit of " + std::to_string(limit) + " (" + limit_name + ")");
  }

  // The materials or the lights: counted, and the count checked against its limit, before
  // any element is read or stored (the count skips over the elements without parsing them).
  template <class T>
  void list(od::value& value, const char* name, std::size_t limit, const char* limit_name,
            std::vector<T>& items,
            T (SceneReader::*read_item)(od::value&, std::size_t) const) const {
    if (kind(value) != od::json_type::array) {
      fail(std::string(name) + " must be an array (got " + type_of(value) + ")");
    }
    od::array array = value.get_array();
    const std::size_t count = array.count_elements();
    check_count(count, limit, name, limit_name);
    items.reserve(count);
    for (od::value item : array) items.push_back((this->*read_item)(item, items.size()));
  }

  std::string not_a_number(od::value& value, const Place& place) const {
    return place.text() + " must be a number (got " + type_of(value) + ")";
  }

  // False if `value` is not a number; one out of double range is not JSON, and one out of
  // float range becomes infinite here, refused by validate_scene.
  static bool read_number(od::value& value, float& number) {
    double result = 0;
    if (value.get_double().get(result) == simdjson::SUCCESS) {
      number = static_cast<float>(result);
      return true;
    }
    if (kind(value) == od::json_type::number) {
      throw simdjson::simdjson_error(simdjson::NUMBER_ERROR);
    }
    return false;
  }

  float number(od::value& value, const Place& place) const {
    float result = 0;
    if (!read_number(value, result)) fail(not_a_number(value, place));
    return result;
  }

  // An array's length is checked before its elements' types, as it always was.
  std::array<float, 3> triple(od::value& value, const Place& place) const {
    if (kind(value) != od::json_type::array) {
      fail(place.text() + " must be an array of 3 numbers (got " + type_of(value) + ")");
    }
    std::array<float, 3> result{};
    std::string problem;
    std::size_t count = 0;
    od::array array = value.get_array();
    for (od::value item : array) {
      if (count < 3 && problem.empty()) {
        if (!read_number(item, result[count])) {
          problem = not_a_number(item, place.with_element(int(count)));
        }
      }
      ++count;
    }
    if (count != 3) {
      fail(place.text() + " must be an array of 3 numbers (got an array of " +
           std::to_string(count) + ")");
    }
    if (!problem.empty()) fail(problem);
    return result;
  }

  std::string text(od::value& value, const Place& place) const {
    if (kind(value) != od::json_type::string) {
      fail(place.text() + " must be a string (got " + type_of(value) + ")");
    }
    return std::string(std::string_view(value.get_string()));
  }

  std::string pass_name(od::value& value, const Place& place) const {
    std::string name = text(value, place);
    if (name.empty()) fail(place.text() + " must name a colour pass (got \"\")");
    return name;
  }

  od::object object(od::value& value, const Place& place) const {
    if (kind(value) != od::json_type::object) {
      fail(place.text() + " must be an object (got " + type_of(value) + ")");
    }
    return value.get_object();
  }

  Material material(od::value& value, std::size_t index) const {
    Keys keys({"materials", index}, kMaterialKeys);
    Material m;
    od::object fields = object(value, keys.place());
    for (od::field field : fields) {
      const std::size_t key = take(keys, field);
      od::value item = field.value();
      const Place at = keys.place().with_key(keys.name(key));
      switch (key) {
        case kName:
          m.name = text(item, at);
          break;
        case kAmbient:
          m.ambient = triple(item, at);
          break;
        case kDiffuse:
          m.diffuse = triple(item, at);
          break;
        case kSpecular:
          m.specular = triple(item, at);
          break;
        case kShininess:
          m.shininess = number(item, at);
          break;
        case kAmbientPass:
          m.ambient_pass = pass_name(item, at);
          break;
        case kDiffusePass:
          m.diffuse_pass = pass_name(item, at);
          break;
        default:
          m.specular_pass = pass_name(item, at);
      }
    }
    require(keys, {kAmbient, kDiffuse, kSpecular, kShininess});
    return m;
  }

  LightType light_type(od::value& value, const Place& place) const {
    const std::string type = text(value, place);
    try {
      return parse_light_type(type);
    } catch (const Error&) {
      fail(place.text() + " must be \"point\", \"directional\" or \"spot\" (got \"" + type + "\")");
    }
  }

  Light light(od::value& value, std::size_t index) const {
    Keys keys({"lights", index}, kLightKeys);
    Light l;
    od::object fields = object(value, keys.place());
    for (od::field field : fields) {
      const std::size_t key = take(keys, field);
      od::value item = field.value();
      const Place at = keys.place().with_key(keys.name(key));
      switch (key) {
        case kType:
          l.type = light_type(item, at);
          break;
        case kPosition:
          l.position = triple(item, at);
          break;
        case kDirection:
          l.direction = triple(item, at);
          break;
        case kIntensity:
          l.intensity = triple(item, at);
          break;
        case kRange:
          l.range = number(item, at);
          break;
        case kAttenuation:
          l.attenuation = triple(item, at);
          break;
        case kInnerCone:
          l.inner_cone_angle = number(item, at);
          break;
        default:
          l.outer_cone_angle = number(item, at);
      }
    }
    // Keys that belong to another type are refused by name, like typos; the type may come
    // after them, so only here.
    const unsigned not_for_type =
        l.type == LightType::directional ? 1u << kPosition | 1u << kRange | 1u << kAttenuation |
                                               1u << kInnerCone | 1u << kOuterCone
        : l.type == LightType::point ? 1u << kDirection | 1u << kInnerCone | 1u << kOuterCone
                                     : 0u;
    for (std::size_t key = 0; key < std::size(kLightKeys); ++key) {
      if ((not_for_type >> key & 1u) && keys.seen(key)) {
        fail(keys.place().with_key(keys.name(key)).text() + " is not allowed on a " +
             to_string(l.type) + " light");
      }
    }
    if (l.type != LightType::directional) require(keys, {kPosition});
    if (l.type != LightType::point) require(keys, {kDirection});
    require(keys, {kIntensity});
    return l;
  }
};

// Refuses a scene text of `bytes` bytes beyond the limit, before it is read further or parsed.
void check_scene_bytes(std::size_t bytes, const std::string& where, const Limits& limits) {
  if (bytes <= limits.max_scene_bytes) return;
  throw Error(where + ": the scene is more than " + std::to_string(limits.max_scene_bytes) +
              " bytes long (max scene bytes)");
}

// Reads `text`, already checked against max_scene_bytes, as a scene. simdjson reads up to
// SIMDJSON_PADDING bytes past the end, so they are appended here, as white space (the
// callers reserve room for them).
Scene parse_text(std::string text, const std::string& where, const Limits& limits) {
  const std::size_t length = text.size();
  text.append(simdjson::SIMDJSON_PADDING, ' ');
  od::parser parser;
  try {
    od::document root = parser.iterate(text.data(), length, text.size());
    return SceneReader(where, limits, text, length).read(root);
  } catch (const simdjson::simdjson_error& error) {
    const std::string reason = why_not_json(std::string_view(text.data(), length));
    if (reason.empty()) {  // JSON after all: simdjson's own limits (4 GiB)
      throw Error(where + ": cannot read the scene (" + error.what() + ")");
    }
    throw Error(where + ": not valid JSON: " + detail::one_line(reason));
  }
}

// Shortest text that reads back as the same float (0.05f is "0.05").
void append_number(std::string& out, float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

void append_key(std::string& out, const char* key) {
  out += '"';
  out += key;
  out += "\": ";
}

void append_triple(std::string& out, const char* key, const std::array<float, 3>& v) {
  append_key(out, key);
  for (std::size_t i = 0; i < 3; ++i) {
    out += i == 0 ? "[" : ", ";
    append_number(out, v[i]);
  }
  out += ']';
}

void append_scalar(std::string& out, const char* key, float value) {
  append_key(out, key);
  append_number(out, value);
}

// A material's name or pass as a JSON string, escaped by nlohmann-json.
void append_string(std::string& out, const char* key, const std::string& value,
                   const std::string& path) {
  append_key(out, key);
  try {
    out += nlohmann::json(value).dump();
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": a material's " + key + " is not valid UTF-8");
  }
}

void append_material(std::string& out, const Material& m, const std::string& path) {
  out += '{';
  if (!m.name.empty()) {
    append_string(out, "name", m.name, path);
    out += ", ";
  }
  append_triple(out, "ambient", m.ambient);
  out += ", ";
  append_triple(out, "diffuse", m.diffuse);
  out += ", ";
  append_triple(out, "specular", m.specular);
  out += ", ";
  append_scalar(out, "shininess", m.shininess);
  const std::pair<const char*, const std::string*> passes[] = {{"ambient_pass", &m.ambient_pass},
                                                               {"diffuse_pass", &m.diffuse_pass},
                                                               {"specular_pass", &m.specular_pass}};
  for (const auto& [key, pass] : passes) {
    if (pass->empty()) continue;
    out += ", ";
    append_string(out, key, *pass, path);
  }
  out += '}';
}

// The keys in the order of docs/formats.md; defaults (point type, no range, no attenuation)
// left out.
void append_light(std::string& out, const Light& l) {
  out += '{';
  if (l.type != LightType::point) {
    append_key(out, "type");
    out += '"';
    out += to_string(l.type);
    out += "\", ";
  }
  if (l.type != LightType::directional) {
    append_triple(out, "position", l.position);
    out += ", ";
  }
  if (l.type != LightType::point) {
    append_triple(out, "direction", l.direction);
    out += ", ";
  }
  if (l.type == LightType::spot) {
    append_scalar(out, "inner_cone_angle", l.inner_cone_angle);
    out += ", ";
    append_scalar(out, "outer_cone_angle", l.outer_cone_angle);
    out += ", ";
  }
  append_triple(out, "intensity", l.intensity);
  if (l.type != LightType::directional) {
    if (l.range != 0) {
      out += ", ";
      append_scalar(out, "range", l.range);
    }
    if (l.has_attenuation()) {
      out += ", ";
      append_triple(out, "attenuation", l.attenuation);
    }
  }
  out += '}';
}

// `items` as a JSON array of one element a line; the text goes to `file` a megabyte at a time.
template <class T, class Append>
void append_list(std::string& out, std::ofstream& file, const char* key,
                 const std::vector<T>& items, Append&& append_item) {
  out += ",\n  ";
  append_key(out, key);
  out += items.empty() ? "[" : "[\n";
  for (std::size_t i = 0; i < items.size(); ++i) {
    out += "    ";
    append_item(out, items[i]);
    out += i + 1 < items.size() ? ",\n" : "\n  ";
    if (out.size() >= (1u << 20)) {
      file.write(out.data(), std::streamsize(out.size()));
      out.clear();
    }
  }
  out += ']';
}

}  // namespace

Scene parse_scene(const std::string& json_text, const std::string& where, const Limits& limits) {
  check_scene_bytes(json_text.size(), where, limits);  // before the copy
  std::string text;
  text.reserve(json_text.size() + simdjson::SIMDJSON_PADDING);
  text = json_text;
  return parse_text(std::move(text), where, limits);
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
  if (!ec) text.reserve(std::size_t(size) + simdjson::SIMDJSON_PADDING);
  std::array<char, 1 << 16> chunk;
  while (in.read(chunk.data(), std::streamsize(chunk.size())) || in.gcount() > 0) {
    text.append(chunk.data(), std::size_t(in.gcount()));
    check_scene_bytes(text.size(), path, limits);
  }
  if (in.bad()) throw Error(path + ": cannot read (" + std::strerror(errno) + ")");
  return parse_text(std::move(text), path, limits);
}

void save_scene(const Scene& scene, const std::string& path) {
  // NaN cannot be written as JSON, and an invalid scene would not load back.
  validate_scene(scene, path);
  detail::write_atomically(path, [&](const std::string& target) {
    std::ofstream file(target, std::ios::binary);
    std::string out = "{\n  ";
    append_triple(out, "observer", scene.observer);
    out += ",\n  ";
    append_triple(out, "background", scene.background);
    append_list(out, file, "materials", scene.materials,
                [&](std::string& text, const Material& m) { append_material(text, m, path); });
    append_list(out, file, "lights", scene.lights, append_light);
    out += "\n}\n";
    file.write(out.data(), std::streamsize(out.size()));
    file.close();
    if (!file) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  });
}

}  // namespace phongcl
