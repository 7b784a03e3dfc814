#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <phongcl/export.hpp>
#include <string>
#include <vector>

namespace phongcl {

using Vec3 = std::array<float, 3>;
using Rgb = std::array<float, 3>;

// Accuracy modes (docs/model.md, accuracy). `reference` evaluates in double precision on the
// device and needs cl_khr_fp64; `precise` keeps max relative error <= 1e-5 against it;
// `fast` keeps it <= 1e-3.
enum class Mode { reference, precise, fast };

PHONGCL_API const char* to_string(Mode mode);
// Accepts "reference", "precise", "fast"; throws Error otherwise.
PHONGCL_API Mode parse_mode(const std::string& name);

struct Material {
  std::string name;
  Rgb ambient{0, 0, 0};   // ka
  Rgb diffuse{0, 0, 0};   // kd
  Rgb specular{0, 0, 0};  // ks
  float shininess = 0;    // alpha >= 0; 0 gives the pseudo-Lambertian lobe
  // Colour passes of the G-buffer (GBuffer::colour_passes) whose values multiply ka, kd
  // or ks at each pixel, per channel (docs/model.md, colour passes); empty: none.
  std::string ambient_pass, diffuse_pass, specular_pass;
};

// The three punctual light types of glTF's KHR_lights_punctual (docs/model.md).
enum class LightType { point, directional, spot };

// "point", "directional", "spot": the scene format's names.
PHONGCL_API const char* to_string(LightType type);
// Accepts those names; throws Error otherwise.
PHONGCL_API LightType parse_light_type(const std::string& name);

// {position, intensity, range} is a point light, as before light types existed.
struct Light {
  Vec3 position{0, 0, 0};  // point and spot; unused by directional lights
  Rgb intensity{0, 0, 0};  // >= 0 per channel
  // Point and spot: > 0: the direct effect fades to zero at this distance; 0: unlimited.
  float range = 0;
  LightType type = LightType::point;
  // Directional and spot: the way the light travels (a spot's axis); non-zero.
  Vec3 direction{0, 0, -1};
  // Spot: the cone's half-angles in radians, 0 <= inner < outer <= pi/2.
  float inner_cone_angle = 0;
  float outer_cone_angle = 0.78539816339744831f;  // pi / 4
  // Point and spot: [c, l, q], factor 1 / (c + l d + q d^2); [1, 0, 0] is none.
  std::array<float, 3> attenuation{1, 0, 0};

  bool has_attenuation() const {
    return attenuation[0] != 1 || attenuation[1] != 0 || attenuation[2] != 0;
  }
};

struct Scene {
  Vec3 observer{0, 0, 0};
  Rgb background{0, 0, 0};
  std::vector<Material> materials;
  std::vector<Light> lights;
};

// A G-buffer as planes of floats (structure of arrays), row-major, top row first.
// A pixel is background when any position or normal component is not finite, the
// normal is zero, or its material index is negative.
struct PHONGCL_API GBuffer {
  int width = 0;
  int height = 0;
  std::vector<float> position_x, position_y, position_z;
  std::vector<float> normal_x, normal_y, normal_z;
  std::vector<int32_t> material;  // empty: material 0 everywhere
  std::string name = "gbuffer";   // what errors call it: load_gbuffer sets the file's path
  // Where a band's rows start in its frame (rows(), load_gbuffer_rows): errors name the
  // frame's pixels. 0 for a whole frame.
  int first_row = 0;
  // Per-pixel colours by pass name ("DiffCol"), each three planes R, G, B of width * height
  // values, for the materials' ambient_pass, diffuse_pass and specular_pass. load_gbuffer
  // reads only the passes it is asked for.
  struct ColourPass {
    std::vector<float> r, g, b;
  };
  std::map<std::string, ColourPass> colour_passes;

  GBuffer() = default;
  GBuffer(int width, int height);  // all pixels background (NaN positions, zero normals)

  std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
  void set_pixel(std::size_t index, Vec3 position, Vec3 normal, int32_t material_index = 0);
  // Whether every plane holds width * height values (the material plane may be empty).
  bool planes_match_size() const;
  // Rows [first, first + row_count) as a G-buffer of their own (a band of the frame),
  // colour passes and name included.
  GBuffer rows(int first, int row_count) const;
};

// A shaded image as planes of floats, one plane per named channel, each width*height
// long: "R", "G", "B", and with AOVs also "ambient.R" ... "specular.B".
struct PHONGCL_API Image {
  int width = 0;
  int height = 0;
  std::vector<std::string> channels;
  std::vector<float> planes;  // channels.size() planes, back to back

  std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
  const float* plane(std::size_t channel) const { return planes.data() + channel * pixel_count(); }
  float* plane(std::size_t channel) { return planes.data() + channel * pixel_count(); }
  // Index of a channel by name; throws Error if absent.
  std::size_t channel_index(const std::string& name) const;
};

// Resource limits on inputs, checked before anything large is allocated: load_gbuffer checks
// the EXR header before reading pixels, load_scene / parse_scene the file size before
// parsing and the array lengths before building the scene. The defaults are generous;
// lower them for untrusted inputs (the tool: --max-pixels, --max-width, ...).
struct Limits {
  std::size_t max_pixels = std::size_t(1) << 28;  // width * height of a G-buffer
  int max_width = 1 << 16;                        // pixels per row
  int max_height = 1 << 16;                       // rows
  std::size_t max_lights = 65536 * 4;
  std::size_t max_materials = 65536;
  std::size_t max_scene_bytes = std::size_t(256) << 20;  // size of a scene JSON text
};

// What one shade did, for `phongcl render --stats`: every shade returns it (Context::shade
// into an Image, DeviceGroup::shade, shade_to_exr), with the pairs and each stage's time
// where ShadeOptions::collect_stats asked for them, else with seconds_shade and bands only.
struct ShadeStats {
  std::uint64_t pairs_total = 0;      // pixels with geometry x lights of non-zero intensity
  std::uint64_t pairs_evaluated = 0;  // of those, the pairs left after light culling
  int tile_size = 0;             // culling tiles are tile_size pixels wide; 0: not culled
  int tile_rows = 0;             // ... and tile_rows high (the fewest of any band's)
  double seconds_cull = 0;       // building the per-tile light lists (host)
  double seconds_build = 0;      // finding the program, building it on first use
  double seconds_upload = 0;     // G-buffer and scene to the device
  double seconds_kernel = 0;     // the shading kernel (device profiling)
  double seconds_read_back = 0;  // the image back to the host
  // The whole call, entry to image on the host: what a program pays per shade, all of the
  // above included (each stage waited for on its own, which can add a little). The first
  // shade of a kernel variant also pays its build (docs/building.md, the kernel cache).
  double seconds_shade = 0;
  // > 0: shaded in this many bands of rows one after another (the device's buffers being
  // too small for one shade, or shade_to_exr's bands)
  int bands = 0;
};

// Tiled light culling (docs/skipping.md): `automatic` culls where a cheap estimate
// says it saves more kernel time than it costs on the host (always for lights with a
// range or a tolerance), `always` and `never` force it either way. The image is the same,
// bit for bit, whichever is chosen (without a tolerance).
enum class Culling { automatic, always, never };

struct ShadeOptions {
  Mode mode = Mode::precise;
  bool aov = false;  // also output ambient, diffuse and specular parts
  // Also output "lightcount": the number of lights shaded in each pixel's tile.
  bool light_count_aov = false;
  // > 0: also skip work whose omission provably changes no pixel by more than this
  // relative amount (docs/skipping.md); 0: only skips that change nothing.
  double tolerance = 0;
  Culling culling = Culling::automatic;
  // Count the pixel-light pairs and time each stage (each waited for on its own, which can
  // add a little) into the ShadeStats the shade returns.
  bool collect_stats = false;
  // On CPU devices, when rows need no padding (width a multiple of 16 pixels, 8 in reference
  // mode), the kernel reads the G-buffer and writes the image in host memory directly
  // (CL_MEM_USE_HOST_PTR) instead of through copies (docs/api.md, zero-copy). The output is the
  // same either way; false always copies.
  bool zero_copy = true;
};

// Checks a scene against docs/model.md (finite values, non-negative intensities and
// shininess, positive or zero range, at least one material) and throws Error naming the
// first problem. `where` prefixes the message (usually the file name).
PHONGCL_API void validate_scene(const Scene& scene, const std::string& where = "scene");

// The colour passes the scene's materials name, each once, in the order first named.
PHONGCL_API std::vector<std::string> colour_passes_used(const Scene& scene);

// Throws Error naming the G-buffer (gbuffer.name) and the first pixel whose material
// index is >= material_count. Every shade checks it.
PHONGCL_API void validate_material_indices(const GBuffer& gbuffer, std::size_t material_count);

}  // namespace phongcl
