// The Python module phongcl (docs/python.md): the C++ API of include/phongcl over numpy
// arrays. Everything that shades, reads, writes, validates or measures is the library's;
// this file only converts arrays and names, and releases the GIL while the library works.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <phongcl/phongcl.hpp>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace py = pybind11;
using namespace py::literals;

namespace {

// ---- numpy arrays in ------------------------------------------------------------------

std::string shape_text(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    text += (d ? ", " : "") + std::to_string(a.shape(d));
  }
  return text + (a.ndim() == 1 ? ",)" : ")");
}

// `value` as a numpy array of a real number type in native byte order, or Error naming `what`.
// Lists and other sequences go through numpy.asarray; float16 and non-native byte orders are
// converted by numpy first (the only inputs copied twice).
py::array real_array(const py::handle& value, const std::string& what) {
  py::array a = py::module_::import("numpy").attr("asarray")(value);
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw phongcl::Error(what + ": dtype " + py::str(a.dtype()).cast<std::string>() +
                         " is not a real number type");
  }
  const bool native = a.dtype().attr("isnative").cast<bool>();
  if (!native || (kind == 'f' && a.itemsize() == 2)) a = a.attr("astype")("float32");
  return a;
}

// Calls f(T()) with T the C++ type of the array's elements (real_array's dtypes).
template <typename F>
void with_element_type(const py::array& a, F&& f) {
  const char kind = a.dtype().kind();
  const py::ssize_t size = a.itemsize();
  if (kind == 'f' && size == 4) return f(float());
  if (kind == 'f' && size == 8) return f(double());
  if (kind == 'f' && size == py::ssize_t(sizeof(long double))) return f((long double)0);
  if (kind == 'i' && size == 1) return f(std::int8_t());
  if (kind == 'i' && size == 2) return f(std::int16_t());
  if (kind == 'i' && size == 4) return f(std::int32_t());
  if (kind == 'i' && size == 8) return f(std::int64_t());
  if (kind == 'u' && size == 1) return f(std::uint8_t());
  if (kind == 'u' && size == 2) return f(std::uint16_t());
  if (kind == 'u' && size == 4) return f(std::uint32_t());
  if (kind == 'u' && size == 8) return f(std::uint64_t());
  throw phongcl::Error("dtype " + py::str(a.dtype()).cast<std::string>() + " is not supported");
}

// An H x W (x C) array's layout, read under the GIL so that the copy can run without it.
struct Layout {
  const char* data;
  py::ssize_t height, width, components;
  py::ssize_t row_stride, pixel_stride, component_stride;  // bytes, any sign
};

Layout layout_of(const py::array& a) {
  const bool planar = a.ndim() == 2;
  return {static_cast<const char*>(a.data()),
          a.shape(0),
          a.shape(1),
          planar ? 1 : a.shape(2),
          a.strides(0),
          a.strides(1),
          planar ? 0 : a.strides(2)};
}

// One row of x, y, z triples into three planes. The planes are the G-buffer's own, never
// the array's memory: __restrict lets the compiler vectorise it (float32 to float32).
template <typename T, typename Out, typename Convert>
void packed_row(const char* __restrict row, Out* __restrict x_plane, Out* __restrict y_plane,
                Out* __restrict z_plane, py::ssize_t width, Convert convert) {
  constexpr auto size = py::ssize_t(sizeof(T));
  const auto at = [&](const char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return convert(v);
  };
  for (py::ssize_t x = 0; x < width; ++x) {
    const char* p = row + x * 3 * size;
    x_plane[x] = at(p);
    y_plane[x] = at(p + size);
    z_plane[x] = at(p + 2 * size);
  }
}

// Copies the array's components into planes[c] (width * height values each, row-major),
// converting each element with `convert`: the one copy of an input. Any strides (negative,
// unaligned, zero); rows of contiguous pixels (numpy's default layout) take tight loops.
template <typename T, typename Out, typename Convert>
void copy_planes(const Layout& l, const std::vector<Out*>& planes, Convert convert) {
  constexpr auto size = py::ssize_t(sizeof(T));
  const auto at = [&](const char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return convert(v);
  };
  const py::ssize_t n = l.components;
  const bool packed_pixels = l.component_stride == size && l.pixel_stride == n * size;
  for (py::ssize_t y = 0; y < l.height; ++y) {
    const char* row = l.data + y * l.row_stride;
    const std::size_t offset = std::size_t(y) * std::size_t(l.width);
    if (packed_pixels && n == 3) {
      packed_row<T>(row, planes[0] + offset, planes[1] + offset, planes[2] + offset, l.width,
                    convert);
      continue;
    }
    for (py::ssize_t c = 0; c < n; ++c) {
      Out* const out = planes[std::size_t(c)] + offset;
      const char* p = row + c * l.component_stride;
      if (l.pixel_stride == size) {
        for (py::ssize_t x = 0; x < l.width; ++x) out[x] = at(p + x * size);
      } else {
        for (py::ssize_t x = 0; x < l.width; ++x) out[x] = at(p + x * l.pixel_stride);
      }
    }
  }
}

// copy_planes without the GIL, large arrays in bands of rows on every core (the copy is part
// of every call from numpy: docs/python.md, overhead).
template <typename Out, typename Convert>
void copy_array(const py::array& a, const std::vector<Out*>& planes, Convert convert) {
  const Layout l = layout_of(a);
  with_element_type(a, [&](auto zero) {
    using T = decltype(zero);
    py::gil_scoped_release release;
    const auto copy_rows = [&](py::ssize_t first, py::ssize_t end) {
      Layout band = l;
      band.data += first * l.row_stride;
      band.height = end - first;
      std::vector<Out*> band_planes;
      for (Out* plane : planes) band_planes.push_back(plane + first * l.width);
      copy_planes<T>(band, band_planes, [&](T v) { return convert(v); });
    };
    constexpr py::ssize_t pixels_per_thread = 1 << 16;
    const py::ssize_t threads = std::clamp<py::ssize_t>(
        std::min<py::ssize_t>(l.height, l.height * l.width / pixels_per_thread), 1,
        std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> helpers;
    for (py::ssize_t t = 1; t < threads; ++t) {
      helpers.emplace_back(copy_rows, l.height * t / threads, l.height * (t + 1) / threads);
    }
    copy_rows(0, l.height / threads);
    for (std::thread& helper : helpers) helper.join();
  });
}

// Sizes the planes a copy then fills, several at once on large G-buffers: their first
// touch (zero-filling fresh pages) costs about as much as the copy itself.
template <typename Plane>
void size_planes(const std::vector<Plane*>& planes, std::size_t count) {
  py::gil_scoped_release release;
  if (count < (std::size_t(1) << 16) || planes.size() < 2) {
    for (Plane* plane : planes) plane->resize(count);
    return;
  }
  std::thread helper([&] {
    for (std::size_t i = 1; i < planes.size(); i += 2) planes[i]->resize(count);
  });
  for (std::size_t i = 0; i < planes.size(); i += 2) planes[i]->resize(count);
  helper.join();
}

void copy_floats(const py::array& a, const std::vector<float*>& planes) {
  copy_array(a, planes, [](auto v) { return static_cast<float>(v); });
}

// Material indices: whole numbers as they are where int32 holds them (negative ones are
// background), beyond it background below and the largest above (which the shade's own
// check refuses); real values as the G-buffer files' float channel (the nearest integer;
// negative or non-finite: background).
template <typename T>
std::int32_t material_index(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    // As the files' reader (host/io/image_io.cpp, material_index), past int32 the
    // largest, which the shade's own check refuses with the pixel named.
    const double value = static_cast<double>(v);
    if (std::isnan(value)) return -1;
    const double rounded = std::nearbyint(value);
    if (rounded < 0) return -1;
    constexpr auto largest = std::numeric_limits<std::int32_t>::max();
    return rounded >= double(largest) ? largest : std::int32_t(rounded);
  } else if constexpr (sizeof(T) < sizeof(std::int32_t) ||
                       (sizeof(T) == sizeof(std::int32_t) && std::is_signed_v<T>)) {
    return std::int32_t(v);
  } else {
    if constexpr (std::is_signed_v<T>) {
      if (v < 0) return -1;
    }
    constexpr auto largest = std::numeric_limits<std::int32_t>::max();
    return std::uint64_t(v) > std::uint64_t(largest) ? largest : std::int32_t(v);
  }
}

// An array that must be `height` x `width` x 3 (or x `width` when components is 0: a plane).
py::array checked(const py::handle& value, const std::string& what, py::ssize_t height,
                  py::ssize_t width, int components) {
  py::array a = real_array(value, what);
  const int ndim = components ? 3 : 2;
  const bool shape_ok = a.ndim() == ndim && (!components || a.shape(2) == components);
  const std::string expected = components ? "H x W x 3" : "H x W";
  if (!shape_ok) {
    throw phongcl::Error(what + ": expected an " + expected + " array, got shape " + shape_text(a));
  }
  if (height >= 0 && (a.shape(0) != height || a.shape(1) != width)) {
    throw phongcl::Error(what + ": shape " + shape_text(a) + " does not match the positions' " +
                         std::to_string(height) + " x " + std::to_string(width));
  }
  return a;
}

phongcl::GBuffer make_gbuffer(const py::object& positions, const py::object& normals,
                              const py::object& material, const py::dict& colour_passes,
                              const std::string& name) {
  // Every array is checked before anything is allocated or copied.
  const py::array p = checked(positions, "positions", -1, -1, 3);
  const py::ssize_t height = p.shape(0), width = p.shape(1);
  if (height > std::numeric_limits<int>::max() || width > std::numeric_limits<int>::max()) {
    throw phongcl::Error("positions: " + shape_text(p) + " is too large");
  }
  const py::array n = checked(normals, "normals", height, width, 3);
  std::optional<py::array> m;
  if (!material.is_none()) m = checked(material, "material", height, width, 0);
  std::vector<std::pair<std::string, py::array>> passes;
  for (const auto& [key, value] : colour_passes) {
    const std::string pass = py::str(key);
    passes.emplace_back(pass, checked(value, "colour pass '" + pass + "'", height, width, 3));
  }

  phongcl::GBuffer g;
  g.width = int(width);
  g.height = int(height);
  g.name = name;
  const std::size_t count = g.pixel_count();
  size_planes(std::vector<std::vector<float>*>{&g.position_x, &g.position_y, &g.position_z,
                                               &g.normal_x, &g.normal_y, &g.normal_z},
              count);
  copy_floats(p, {g.position_x.data(), g.position_y.data(), g.position_z.data()});
  copy_floats(n, {g.normal_x.data(), g.normal_y.data(), g.normal_z.data()});
  if (m) {
    g.material.resize(count);
    copy_array(*m, std::vector<std::int32_t*>{g.material.data()},
               [](auto v) { return material_index(v); });
  }
  for (const auto& [pass, array] : passes) {
    phongcl::GBuffer::ColourPass& planes = g.colour_passes[pass];
    size_planes(std::vector<std::vector<float>*>{&planes.r, &planes.g, &planes.b}, count);
    copy_floats(array, {planes.r.data(), planes.g.data(), planes.b.data()});
  }
  return g;
}

// Planes of a G-buffer back as an H x W x C float32 array (a copy).
py::array_t<float> stacked(const phongcl::GBuffer& g, const std::vector<const float*>& planes) {
  const std::size_t c = planes.size();
  py::array_t<float> out({py::ssize_t(g.height), py::ssize_t(g.width), py::ssize_t(c)});
  float* data = out.mutable_data();
  for (std::size_t i = 0; i < g.pixel_count(); ++i) {
    for (std::size_t k = 0; k < c; ++k) data[i * c + k] = planes[k][i];
  }
  return out;
}

// ---- images out and in --------------------------------------------------------------

// The library's image as an H x W x C float32 array over its own planes (channel c of pixel
// (y, x) at planes[c * H * W + y * W + x]: numpy's strides say so without a copy). The
// array's base owns the image.
py::array image_array(phongcl::Image&& image) {
  auto* owned = new phongcl::Image(std::move(image));
  py::object base = py::cast(owned, py::return_value_policy::take_ownership);
  const auto f = py::ssize_t(sizeof(float));
  const py::ssize_t h = owned->height, w = owned->width;
  return py::array_t<float>({h, w, py::ssize_t(owned->channels.size())}, {w * f, f, h * w * f},
                            owned->planes.data(), base);
}

// The library image that `a` is the whole, untouched view of (image_array's output), else null.
const phongcl::Image* viewed_image(const py::array& a) {
  const py::object base = a.base();
  if (!base || !py::isinstance<phongcl::Image>(base)) return nullptr;  // null: owns its data
  const auto* image = base.cast<const phongcl::Image*>();
  const auto f = py::ssize_t(sizeof(float));
  const py::ssize_t h = image->height, w = image->width;
  const bool whole = py::isinstance<py::array_t<float>>(a) && a.ndim() == 3 &&
                     a.data() == static_cast<const void*>(image->planes.data()) &&
                     a.shape(0) == h && a.shape(1) == w &&
                     a.shape(2) == py::ssize_t(image->channels.size()) && a.strides(0) == w * f &&
                     a.strides(1) == f && a.strides(2) == h * w * f;
  return whole ? image : nullptr;
}

// An H x W x C array as a library image with these channel names: the library's own image
// where the array is a whole view of one (no copy), else a copy. `channels` defaults to
// the viewed image's names, or R, G, B for three channels.
struct ImageInput {
  std::optional<phongcl::Image> copy;
  const phongcl::Image* image = nullptr;
};

ImageInput image_input(const py::handle& value,
                       const std::optional<std::vector<std::string>>& channels,
                       const std::string& what) {
  ImageInput in;
  const py::array a = real_array(value, what);
  if (a.ndim() != 3) {
    throw phongcl::Error(what + ": expected an H x W x C array, got shape " + shape_text(a));
  }
  const phongcl::Image* viewed = viewed_image(a);
  if (viewed && (!channels || *channels == viewed->channels)) {
    in.image = viewed;
    return in;
  }
  std::vector<std::string> names;
  if (channels) {
    names = *channels;
  } else if (viewed) {
    names = viewed->channels;
  } else if (a.shape(2) == 3) {
    names = {"R", "G", "B"};
  } else {
    throw phongcl::Error(what + ": " + std::to_string(a.shape(2)) +
                         " channels need their names (channels=)");
  }
  if (py::ssize_t(names.size()) != a.shape(2)) {
    throw phongcl::Error(what + ": " + std::to_string(names.size()) + " channel names for " +
                         std::to_string(a.shape(2)) + " channels");
  }
  phongcl::Image& image = in.copy.emplace();
  image.width = int(a.shape(1));
  image.height = int(a.shape(0));
  image.channels = names;
  image.planes.resize(image.pixel_count() * names.size());
  std::vector<float*> planes;
  for (std::size_t c = 0; c < names.size(); ++c) planes.push_back(image.plane(c));
  copy_floats(a, planes);
  in.image = &image;
  return in;
}

// ---- options ----------------------------------------------------------------------------

phongcl::Culling parse_culling(const std::string& name) {
  if (name == "automatic") return phongcl::Culling::automatic;
  if (name == "always") return phongcl::Culling::always;
  if (name == "never") return phongcl::Culling::never;
  throw phongcl::Error("unknown culling '" + name + "' (expected automatic, always or never)");
}

phongcl::ShadeOptions shade_options(const std::string& mode, double tolerance, bool aov,
                                    const std::string& culling) {
  phongcl::ShadeOptions options;
  options.mode = phongcl::parse_mode(mode);
  options.tolerance = tolerance;
  options.aov = aov;
  options.culling = parse_culling(culling);
  return options;
}

// What shade() returns: (image, channels, stats), a named tuple. Never destroyed: it may
// be needed until the interpreter ends.
const py::object& shade_result_type() {
  static const auto* type = new py::object(
      py::module_::import("collections").attr("namedtuple")("ShadeResult", "image channels stats"));
  return *type;
}

py::object shade_result(phongcl::Image&& image, const py::object& stats) {
  py::list channels = py::cast(image.channels);
  py::array array = image_array(std::move(image));
  return shade_result_type()(array, channels, stats);
}

// Shades on a Context or a DeviceGroup with the GIL released.
template <typename Shader>
py::object shade(Shader& shader, const phongcl::GBuffer& gbuffer, const phongcl::Scene& scene,
                 const std::string& mode, double tolerance, bool aov, const std::string& culling,
                 bool with_stats) {
  phongcl::ShadeOptions options = shade_options(mode, tolerance, aov, culling);
  options.collect_stats = with_stats;
  phongcl::Image image;
  phongcl::ShadeStats stats;
  {
    py::gil_scoped_release release;
    stats = shader.shade(gbuffer, scene, options, image);
  }
  return shade_result(std::move(image), with_stats ? py::cast(stats) : py::none());
}

// A scene from a dict of the JSON format's keys: serialised by Python's json and read by the
// library's own parser, so that the keys, the checks and the messages are the file's.
phongcl::Scene scene_from_dict(const py::dict& keys, const std::string& where) {
  // numpy arrays and scalars stand for their values.
  const py::cpp_function plain([](const py::handle& value) -> py::object {
    if (py::hasattr(value, "tolist")) return value.attr("tolist")();
    throw py::type_error(py::str(value.get_type().attr("__name__")).cast<std::string>() +
                         " is not a JSON value");
  });
  std::string text;
  try {
    text = py::module_::import("json").attr("dumps")(keys, "default"_a = plain).cast<std::string>();
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_TypeError) && !e.matches(PyExc_ValueError)) throw;
    throw phongcl::Error(where + ": " + py::str(e.value()).cast<std::string>());
  }
  return phongcl::parse_scene(text, where);
}

std::string device_repr(const phongcl::DeviceInfo& d) {
  return "<phongcl.DeviceInfo " + std::to_string(d.index) + ": " + d.name + " (" + d.platform +
         ")>";
}

std::vector<int> device_indices(const std::variant<std::string, std::vector<int>>& devices) {
  if (const auto* text = std::get_if<std::string>(&devices))
    return phongcl::parse_device_list(*text);
  return std::get<std::vector<int>>(devices);
}

}  // namespace

PYBIND11_MODULE(_phongcl, m) {
  m.doc() =
      "phongcl: Phong deferred shading of G-buffers with OpenCL, from numpy arrays "
      "(docs/python.md).";

  py::object error = py::register_exception<phongcl::Error>(m, "Error", PyExc_RuntimeError);
  error.doc() = "Every problem phongcl reports: the library's one-line message (a RuntimeError).";
  error.attr("__module__") = "phongcl";  // tracebacks say phongcl.Error

  py::class_<phongcl::Image>(m, "_Image", "The library's image behind a shaded array.");
  py::object result = shade_result_type();
  result.attr("__module__") = "phongcl";
  result.attr("__doc__") =
      "ShadeResult(image, channels, stats): a shade's H x W x C float32 image, its channel "
      "names and its ShadeStats.";
  m.attr("ShadeResult") = result;

  py::class_<phongcl::DeviceInfo>(m, "DeviceInfo", "An OpenCL device, as devices() lists it.")
      .def_readonly("index", &phongcl::DeviceInfo::index, "Its index: Context(device=index).")
      .def_readonly("platform", &phongcl::DeviceInfo::platform)
      .def_readonly("name", &phongcl::DeviceInfo::name)
      .def_readonly("version", &phongcl::DeviceInfo::version)
      .def_readonly("is_cpu", &phongcl::DeviceInfo::is_cpu)
      .def_readonly("has_fp64", &phongcl::DeviceInfo::has_fp64,
                    "Whether it has double precision (mode='reference' needs it).")
      .def_readonly("compute_units", &phongcl::DeviceInfo::compute_units)
      .def_readonly("global_memory_bytes", &phongcl::DeviceInfo::global_memory_bytes)
      .def_readonly("max_allocation_bytes", &phongcl::DeviceInfo::max_allocation_bytes)
      .def("__repr__", &device_repr);

  m.def(
      "devices", [] { return phongcl::list_devices(); },
      "devices() -> list[DeviceInfo]\n\nEvery OpenCL device of every platform, in a stable order.");

  py::class_<phongcl::ShadeStats>(m, "ShadeStats", "What one shade did.")
      .def_readonly("pairs_total", &phongcl::ShadeStats::pairs_total,
                    "Pixels with geometry x lights of non-zero intensity.")
      .def_readonly("pairs_evaluated", &phongcl::ShadeStats::pairs_evaluated,
                    "Of those, the pairs left after light culling.")
      .def_readonly("tile_size", &phongcl::ShadeStats::tile_size,
                    "Culling tiles' width in pixels; 0: not culled.")
      .def_readonly("tile_rows", &phongcl::ShadeStats::tile_rows,
                    "Culling tiles' height in rows (the fewest of any band's); 0: not culled.")
      .def_readonly("seconds_cull", &phongcl::ShadeStats::seconds_cull)
      .def_readonly("seconds_build", &phongcl::ShadeStats::seconds_build)
      .def_readonly("seconds_upload", &phongcl::ShadeStats::seconds_upload)
      .def_readonly("seconds_kernel", &phongcl::ShadeStats::seconds_kernel)
      .def_readonly("seconds_read_back", &phongcl::ShadeStats::seconds_read_back)
      .def_readonly("bands", &phongcl::ShadeStats::bands,
                    "> 0: shaded in this many bands of rows one after another.")
      .def("__repr__", [](const phongcl::ShadeStats& s) {
        return "<phongcl.ShadeStats pairs " + std::to_string(s.pairs_evaluated) + " of " +
               std::to_string(s.pairs_total) + ", kernel " + std::to_string(s.seconds_kernel) +
               " s>";
      });

  py::class_<phongcl::ErrorStats>(m, "ErrorStats",
                                  "The error of an image against a reference (docs/model.md).")
      .def_readonly("max_relative", &phongcl::ErrorStats::max_relative)
      .def_readonly("mean_relative", &phongcl::ErrorStats::mean_relative)
      .def_readonly("max_absolute", &phongcl::ErrorStats::max_absolute)
      .def_readonly("max_ulps", &phongcl::ErrorStats::max_ulps)
      .def_readonly("worst_pixel", &phongcl::ErrorStats::worst_pixel,
                    "Index y * width + x of the pixel with the largest relative error.")
      .def_readonly("worst_channel", &phongcl::ErrorStats::worst_channel)
      .def_readonly("non_finite", &phongcl::ErrorStats::non_finite)
      .def("__repr__", [](const phongcl::ErrorStats& e) {
        return "<phongcl.ErrorStats max_relative " + std::to_string(e.max_relative) + ">";
      });

  py::class_<phongcl::Scene>(
      m, "Scene", "A scene: observer, background, materials and lights (docs/formats.md).")
      .def(py::init(&scene_from_dict), "keys"_a, "where"_a = "scene",
           "Scene(keys, where='scene')\n\n"
           "A scene from a dict with the scene JSON's keys (lists or numpy arrays for vectors).\n"
           "It is read by the library's scene reader, so the checks and messages are the\n"
           "file's, prefixed by `where` instead of the file name. Raises phongcl.Error.")
      .def_static(
          "from_json",
          [](const std::string& text, const std::string& where) {
            return phongcl::parse_scene(text, where);
          },
          "text"_a, "where"_a = "scene", "A scene from the text of a scene JSON file.")
      .def_property_readonly(
          "observer", [](const phongcl::Scene& s) { return s.observer; }, "The eye point.")
      .def_property_readonly("background", [](const phongcl::Scene& s) { return s.background; })
      .def_property_readonly("material_count",
                             [](const phongcl::Scene& s) { return s.materials.size(); })
      .def_property_readonly("light_count", [](const phongcl::Scene& s) { return s.lights.size(); })
      .def_property_readonly(
          "colour_passes", &phongcl::colour_passes_used,
          "The colour passes the materials name, each once: what load_gbuffer reads for it.")
      .def("__repr__", [](const phongcl::Scene& s) {
        return "<phongcl.Scene " + std::to_string(s.materials.size()) + " materials, " +
               std::to_string(s.lights.size()) + " lights>";
      });

  m.def(
      "load_scene", [](const std::string& path) { return phongcl::load_scene(path); }, "path"_a,
      "load_scene(path) -> Scene\n\nReads a scene JSON file. Raises phongcl.Error naming the "
      "file and the key.");

  py::class_<phongcl::GBuffer>(m, "GBuffer",
                               "A G-buffer: positions, normals, material indices "
                               "and colour passes, as the library's planes.")
      .def(py::init(&make_gbuffer), "positions"_a, "normals"_a, "material"_a = py::none(),
           "colour_passes"_a = py::dict(), "name"_a = "gbuffer",
           "GBuffer(positions, normals, material=None, colour_passes={}, name='gbuffer')\n\n"
           "positions and normals: H x W x 3 arrays of world positions and normals; material:\n"
           "an H x W array of material indices (None: material 0 everywhere; negative:\n"
           "background; real values are rounded as the EXR files' are); colour_passes: name ->\n"
           "H x W x 3 array of colours (Blender's DiffCol, GlossCol). Any real dtype and any\n"
           "strides (float64, views, Blender's flipped buffers): each array is copied once into\n"
           "the library's float32 planes, top row first. A pixel is background where a\n"
           "position or normal is not finite or the normal is zero. `name` is what errors call\n"
           "it. Raises phongcl.Error for a shape or dtype it cannot take, before copying.")
      .def_readonly("width", &phongcl::GBuffer::width)
      .def_readonly("height", &phongcl::GBuffer::height)
      .def_readonly("name", &phongcl::GBuffer::name)
      .def_property_readonly(
          "shape", [](const phongcl::GBuffer& g) { return py::make_tuple(g.height, g.width); })
      .def_property_readonly(
          "colour_passes",
          [](const phongcl::GBuffer& g) {
            std::vector<std::string> names;
            for (const auto& pass : g.colour_passes) names.push_back(pass.first);
            return names;
          },
          "The names of its colour passes.")
      .def_property_readonly(
          "positions",
          [](const phongcl::GBuffer& g) {
            return stacked(g, {g.position_x.data(), g.position_y.data(), g.position_z.data()});
          },
          "The positions as an H x W x 3 float32 array (a copy).")
      .def_property_readonly(
          "normals",
          [](const phongcl::GBuffer& g) {
            return stacked(g, {g.normal_x.data(), g.normal_y.data(), g.normal_z.data()});
          },
          "The normals as an H x W x 3 float32 array (a copy).")
      .def_property_readonly(
          "material",
          [](const phongcl::GBuffer& g) -> py::object {
            if (g.material.empty()) return py::none();
            py::array_t<std::int32_t> out({py::ssize_t(g.height), py::ssize_t(g.width)});
            std::memcpy(out.mutable_data(), g.material.data(),
                        g.material.size() * sizeof(std::int32_t));
            return std::move(out);
          },
          "The material indices as an H x W int32 array (a copy), or None (material 0).")
      .def("__repr__", [](const phongcl::GBuffer& g) {
        return "<phongcl.GBuffer '" + g.name + "' " + std::to_string(g.width) + " x " +
               std::to_string(g.height) + ">";
      });

  m.def(
      "load_gbuffer",
      [](const std::string& path, const phongcl::Scene* scene,
         const std::optional<std::vector<std::string>>& colour_passes) {
        if (scene && colour_passes) {
          throw phongcl::Error(path + ": give load_gbuffer a scene or colour_passes, not both");
        }
        py::gil_scoped_release release;
        if (scene) return phongcl::load_gbuffer(path, *scene);
        return phongcl::load_gbuffer(path, {}, colour_passes.value_or(std::vector<std::string>{}));
      },
      "path"_a, "scene"_a = py::none(), "colour_passes"_a = py::none(),
      "load_gbuffer(path, scene=None, colour_passes=None) -> GBuffer\n\n"
      "Reads a G-buffer EXR: P/N/material channels or Blender's multilayer\n"
      "<layer>.Position/Normal/IndexMA, and the colour passes the scene's materials name (or\n"
      "those in colour_passes). Raises phongcl.Error naming the file.");
  m.def(
      "save_gbuffer",
      [](const phongcl::GBuffer& g, const std::string& path) { phongcl::save_gbuffer(g, path); },
      "gbuffer"_a, "path"_a, py::call_guard<py::gil_scoped_release>(),
      "save_gbuffer(gbuffer, path)\n\nWrites a G-buffer EXR (float32 P, N, material and "
      "colour-pass channels) that load_gbuffer and `phongcl render` read.");

  static const char* shade_doc =
      "shade(gbuffer, scene, mode='precise', tolerance=0, aov=False, culling='automatic',\n"
      "      stats=True) -> ShadeResult\n\n"
      "Shades the G-buffer with the scene. mode: 'reference' (double precision), 'precise'\n"
      "(float32, max relative error 1e-5 against reference) or 'fast' (1e-3); tolerance > 0\n"
      "also skips work that changes no pixel by more than that relative amount; aov: also\n"
      "the ambient, diffuse and specular parts; culling: 'automatic', 'always' or 'never'\n"
      "(the same image). Returns the named tuple (image, channels, stats): image an\n"
      "H x W x C float32 array over the library's own image (no copy), channels its names\n"
      "('R', 'G', 'B', ...), stats a ShadeStats (None with stats=False, which spares the\n"
      "shade the waits and counts that timing its stages takes). The GIL is released while\n"
      "it shades, so several threads may shade at once. Raises phongcl.Error (a bad scene,\n"
      "a material index beyond the scene's materials, a device failure).";

  py::class_<phongcl::Context>(m, "Context", "One OpenCL device and its command queues.")
      .def(py::init([](std::optional<int> device) {
             return device ? std::make_unique<phongcl::Context>(*device)
                           : std::make_unique<phongcl::Context>();
           }),
           "device"_a = py::none(), py::call_guard<py::gil_scoped_release>(),
           "Context(device=None)\n\nA context on device `device` (an index of devices()); None: "
           "the device PHONGCL_DEVICE names, else the first CPU device.")
      .def_property_readonly("device", &phongcl::Context::device, py::return_value_policy::copy,
                             "Its DeviceInfo.")
      .def("shade", &shade<phongcl::Context>, "gbuffer"_a, "scene"_a, "mode"_a = "precise",
           "tolerance"_a = 0.0, "aov"_a = false, "culling"_a = "automatic", "stats"_a = true,
           shade_doc)
      .def("__repr__", [](const phongcl::Context& c) {
        return "<phongcl.Context on " + device_repr(c.device()) + ">";
      });

  py::class_<phongcl::DeviceGroup>(m, "DeviceGroup",
                                   "Several devices shading each frame together, in bands of "
                                   "rows; the image is the same as one device's.")
      .def(py::init([](std::optional<std::variant<std::string, std::vector<int>>> devices) {
             if (!devices) return std::make_unique<phongcl::DeviceGroup>();
             const std::vector<int> indices = device_indices(*devices);
             py::gil_scoped_release release;
             return std::make_unique<phongcl::DeviceGroup>(indices);
           }),
           "devices"_a = py::none(),
           "DeviceGroup(devices=None)\n\ndevices: a list of device indices (one may repeat), or "
           "'all' or '0,1'; None: the default device alone.")
      .def_property_readonly("size", &phongcl::DeviceGroup::size)
      .def_property_readonly("last_band_rows", &phongcl::DeviceGroup::last_band_rows,
                             "Rows of the last frame each member shaded.")
      .def("shade", &shade<phongcl::DeviceGroup>, "gbuffer"_a, "scene"_a, "mode"_a = "precise",
           "tolerance"_a = 0.0, "aov"_a = false, "culling"_a = "automatic", "stats"_a = true,
           shade_doc);

  m.def(
      "save_image",
      [](const py::object& image, const std::string& path,
         const std::optional<std::vector<std::string>>& channels, float exposure,
         const std::string& compression) {
        const ImageInput in = image_input(image, channels, "image");
        phongcl::SaveOptions options;
        options.exposure = exposure;
        options.compression = compression;
        py::gil_scoped_release release;
        phongcl::save_image(*in.image, path, options);
      },
      "image"_a, "path"_a, "channels"_a = py::none(), "exposure"_a = 0.0f, "compression"_a = "zip",
      "save_image(image, path, channels=None, exposure=0, compression='zip')\n\n"
      "Writes an H x W x C image: '.exr' float32, every channel; '.png'/'.jpg' R, G, B times\n"
      "2**exposure, clamped, sRGB, 8 bits. A shade's image needs no channel names; another\n"
      "array of 3 channels is R, G, B. Written under a temporary name and renamed into place.");
  m.def(
      "load_image",
      [](const std::string& path) {
        phongcl::Image image;
        {
          py::gil_scoped_release release;
          image = phongcl::load_image(path);
        }
        py::list channels = py::cast(image.channels);
        return py::make_tuple(image_array(std::move(image)), channels);
      },
      "path"_a,
      "load_image(path) -> (image, channels)\n\nReads an EXR image as an H x W x C float32 array "
      "and its channel names.");
  m.def(
      "compare_images",
      [](const py::object& image, const py::object& reference,
         const std::optional<std::vector<std::string>>& channels,
         const std::optional<std::vector<std::string>>& reference_channels) {
        const ImageInput out = image_input(image, channels, "image");
        const ImageInput ref = image_input(reference, reference_channels, "reference");
        py::gil_scoped_release release;
        return phongcl::compare_images(*out.image, *ref.image);
      },
      "image"_a, "reference"_a, "channels"_a = py::none(), "reference_channels"_a = py::none(),
      "compare_images(image, reference, channels=None, reference_channels=None) -> ErrorStats\n\n"
      "The error of `image` against `reference` over the channels they share: relative error\n"
      "|out - ref| / max(|ref|, 1e-6 * max(ref)), its maximum and mean, the largest absolute\n"
      "error and ulps, the worst pixel and channel.");

  m.def(
      "render_sequence",
      [](phongcl::DeviceGroup& devices, const std::string& gbuffer_pattern,
         const std::string& scene_pattern, const std::string& out_pattern, int first_frame,
         int last_frame, const std::string& mode, double tolerance, bool aov,
         const std::string& culling, float exposure, const std::string& compression) {
        phongcl::SequenceOptions sequence;
        sequence.gbuffer_pattern = gbuffer_pattern;
        sequence.scene_pattern = scene_pattern;
        sequence.out_pattern = out_pattern;
        sequence.first_frame = first_frame;
        sequence.last_frame = last_frame;
        sequence.shade = shade_options(mode, tolerance, aov, culling);
        sequence.save.exposure = exposure;
        sequence.save.compression = compression;
        py::gil_scoped_release release;
        phongcl::render_sequence(devices, sequence);
      },
      "devices"_a, "gbuffer_pattern"_a, "scene_pattern"_a, "out_pattern"_a, "first_frame"_a = 1,
      "last_frame"_a = 1, "mode"_a = "precise", "tolerance"_a = 0.0, "aov"_a = false,
      "culling"_a = "automatic", "exposure"_a = 0.0f, "compression"_a = "zip",
      "render_sequence(devices, gbuffer_pattern, scene_pattern, out_pattern, first_frame=1,\n"
      "                last_frame=1, mode='precise', tolerance=0, aov=False,\n"
      "                culling='automatic', exposure=0, compression='zip')\n\n"
      "Shades frames first_frame..last_frame on a DeviceGroup: patterns with '%04d' (printf's\n"
      "%d) for the frame number. EXR frames are read, shaded and written band by band (a\n"
      "sequence holds bands, not whole frames); PNG and JPEG frames are shaded whole, the next\n"
      "frame read and the last one written while one is shaded. Each output is what\n"
      "load_gbuffer, shade and save_image give for that frame.");
  m.def(
      "shade_to_exr",
      [](phongcl::DeviceGroup& devices, const phongcl::GBuffer& gbuffer,
         const phongcl::Scene& scene, const std::string& path, const std::string& mode,
         double tolerance, bool aov, const std::string& culling, float exposure,
         const std::string& compression, int band_rows) {
        const phongcl::ShadeOptions options = shade_options(mode, tolerance, aov, culling);
        phongcl::SaveOptions save;
        save.exposure = exposure;
        save.compression = compression;
        py::gil_scoped_release release;
        phongcl::shade_to_exr(devices, gbuffer, scene, options, path, save, band_rows);
      },
      "devices"_a, "gbuffer"_a, "scene"_a, "path"_a, "mode"_a = "precise", "tolerance"_a = 0.0,
      "aov"_a = false, "culling"_a = "automatic", "exposure"_a = 0.0f, "compression"_a = "zip",
      "band_rows"_a = 0,
      "shade_to_exr(devices, gbuffer, scene, path, mode='precise', tolerance=0, aov=False,\n"
      "             culling='automatic', exposure=0, compression='zip', band_rows=0)\n\n"
      "Shades a large frame band by band into the EXR file `path`, each band written while\n"
      "the next is shaded, so the whole image is never in memory. The same bytes as\n"
      "save_image of shade's image.");

  // For bench/python_overhead.py: the C++ whole shade timed in C++ on the same inputs.
  m.def(
      "_time_whole_shade",
      [](phongcl::Context& context, const phongcl::GBuffer& gbuffer, const phongcl::Scene& scene,
         const std::string& mode, int repeat, bool with_stats) {
        py::gil_scoped_release release;
        phongcl::ShadeOptions options = shade_options(mode, 0, false, "automatic");
        options.collect_stats = with_stats;
        std::vector<double> seconds;
        for (int i = 0; i < repeat; ++i) {
          const auto start = std::chrono::steady_clock::now();
          const phongcl::Image image = context.shade(gbuffer, scene, options);
          seconds.push_back(
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        }
        return seconds;
      },
      "context"_a, "gbuffer"_a, "scene"_a, "mode"_a, "repeat"_a, "stats"_a);
}
