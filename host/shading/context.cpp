#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <phongcl/context.hpp>
#include <phongcl/detail/measure.hpp>
#include <phongcl/tuning.hpp>

#include "accuracy.h"
#include "bands.hpp"
#include "culling.hpp"
#include "devices.hpp"
#include "kernel_arguments.hpp"
#include "layout.h"
#include "program_cache.hpp"
#include "queue_pool.hpp"

namespace phongcl::kernels {
extern const char* const phong_source;
}

namespace phongcl {
namespace {

// The layouts shared with kernels/phong.cl (kernels/layout.h).
constexpr std::size_t kLightStride = PHONGCL_LIGHT_STRIDE;
constexpr std::size_t kShapeStride = PHONGCL_SHAPE_STRIDE;
constexpr std::size_t kMaterialStride = PHONGCL_MATERIAL_STRIDE;

const std::vector<std::string>& output_channels(bool aov) {
  static const std::vector<std::string> color{"R", "G", "B"};
  static const std::vector<std::string> with_aov{
      "R",         "G",         "B",         "ambient.R",  "ambient.G",  "ambient.B",
      "diffuse.R", "diffuse.G", "diffuse.B", "specular.R", "specular.G", "specular.B"};
  return aov ? with_aov : color;
}

// What a mode's kernel is built and launched with on a device (phongcl/tuning.hpp): the
// device's settings for precise and fast; reference keeps 8 doubles a work-item (one
// AVX-512 register) and precise's work-group size. Work-groups matter: left to itself,
// PoCL 3.1 makes groups of 4096 work-items, four for a 512 x 512 image shared out unevenly
// between the CPU's threads; 64 was 20 to 25 % faster on the AVX-512 machine.
KernelSettings settings_of(const DeviceSettings& device, Mode mode) {
  if (mode != Mode::reference) return device.of(mode);
  return {8, device.precise.work_group_size};
}

// Pixels per row on the device: the width padded to whole work-items.
std::size_t padded_row_pixels(int width, const KernelSettings& settings) {
  const std::size_t vector = std::size_t(settings.pixels_per_work_item);
  return (std::size_t(width) + vector - 1) / vector * vector;
}

// Twice the shininess shared by every material when the mode raises to it by a
// multiplication chain: a whole or half number from 1 to the mode's longest chain
// (accuracy.h), else 0.
int shared_shininess_halves(const Scene& scene, Mode mode) {
  if (mode == Mode::reference) return 0;
  const float first = scene.materials.front().shininess;
  for (const Material& m : scene.materials) {
    if (m.shininess != first) return 0;
  }
  const float longest =
      mode == Mode::fast ? PHONGCL_FAST_LONGEST_CHAIN : PHONGCL_PRECISE_LONGEST_CHAIN;
  const float halves = 2 * first;
  return first >= 1 && first <= longest && halves == std::floor(halves) ? int(halves) : 0;
}

// PoCL's compiler lowers __builtin_reduce_or/and to a few instructions where its any()
// and all() branch per lane; other implementations may not know the builtins at all.
bool device_has_fast_lane_reductions(const DeviceInfo& device) {
  return device.platform.find("Portable Computing Language") != std::string::npos;
}

// What the kernel is built for, chosen from device, mode and scene (kernels/phong.cl's
// header lists the options and their defaults).
struct KernelConfig {
  std::string build_options;
};

// The coefficients a colour pass may multiply per pixel (ka, kd, ks): what names its pass,
// and how the kernel is told and reads it. ColourFactors' and Job's [kind] arrays are in
// this order.
struct PassKind {
  std::string Material::*pass;  // the material's pass name for it (empty: none)
  const char* scene_key;        // the scene file's key, for messages
  const char* build_option;     // the kernel reads the planes only with it
  KernelArgument planes[3];     // the kernel's R, G, B plane arguments
};
const PassKind kPassKinds[3] = {{&Material::ambient_pass,
                                 "ambient_pass",
                                 " -DAMBIENT_PASS",
                                 {kAmbientPassR, kAmbientPassG, kAmbientPassB}},
                                {&Material::diffuse_pass,
                                 "diffuse_pass",
                                 " -DDIFFUSE_PASS",
                                 {kDiffusePassR, kDiffusePassG, kDiffusePassB}},
                                {&Material::specular_pass,
                                 "specular_pass",
                                 " -DSPECULAR_PASS",
                                 {kSpecularPassR, kSpecularPassG, kSpecularPassB}}};

bool any_pass_of_kind(const Scene& scene, const PassKind& kind) {
  return std::any_of(scene.materials.begin(), scene.materials.end(),
                     [&](const Material& m) { return !(m.*kind.pass).empty(); });
}

// How many of ka, kd and ks some material takes from a colour pass: three planes each.
int colour_pass_kinds(const Scene& scene) {
  return int(std::count_if(std::begin(kPassKinds), std::end(kPassKinds),
                           [&](const PassKind& kind) { return any_pass_of_kind(scene, kind); }));
}

KernelConfig configure_kernel(Mode mode, bool aov, bool material_plane, const Scene& scene,
                              const std::vector<Light>& lights, const DeviceInfo& device,
                              const KernelSettings& settings) {
  KernelConfig config;
  std::string& options = config.build_options;
  options = "-cl-std=CL1.2 -DWIDTH=" + std::to_string(settings.pixels_per_work_item);
  if (device_has_fast_lane_reductions(device)) options += " -DLANE_REDUCTIONS";
  if (mode == Mode::precise && device.has_fp64) options += " -DRESCUE_IN_DOUBLE";
  if (mode == Mode::reference) options += " -DREAL_DOUBLE";
  const bool any_specular =
      std::any_of(scene.materials.begin(), scene.materials.end(), [](const Material& m) {
        return m.specular[0] > 0 || m.specular[1] > 0 || m.specular[2] > 0;
      });
  if (!any_specular) options += " -DNO_SPECULAR";
  if (!material_plane) options += " -DNO_MATERIAL_PLANE";
  if (mode == Mode::fast) options += " -DFAST";
  if (int halves = shared_shininess_halves(scene, mode))
    options += " -DSHININESS_HALVES=" + std::to_string(halves);
  if (aov) options += " -DWITH_AOV";
  // Each light type and factor only where the scene has it: a scene of point lights runs
  // the light loop it always ran.
  auto any_light = [&](auto predicate) {
    return std::any_of(lights.begin(), lights.end(), predicate);
  };
  if (any_light([](const Light& l) { return l.type == LightType::directional; })) {
    options += " -DDIRECTIONAL_LIGHTS";
  }
  if (any_light([](const Light& l) { return l.type == LightType::spot; }))
    options += " -DSPOT_LIGHTS";
  if (any_light(
          [](const Light& l) { return l.type != LightType::directional && l.has_attenuation(); })) {
    options += " -DATTENUATION";
  }
  for (const PassKind& kind : kPassKinds) {
    if (any_pass_of_kind(scene, kind)) options += kind.build_option;
  }
  return config;
}

// The device time of a finished kernel run, from its profiling events (the queues profile).
double kernel_seconds(const cl::Event& done) {
  return double(done.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                done.getProfilingInfo<CL_PROFILING_COMMAND_START>()) *
         1e-9;
}

void validate_gbuffer_shape(const GBuffer& gbuffer) {
  if (gbuffer.width < 0 || gbuffer.height < 0) throw Error("gbuffer: negative size");
  if (!gbuffer.planes_match_size()) throw Error("gbuffer: a plane's size is not width * height");
  const std::size_t count = gbuffer.pixel_count();
  // Every plane offset must fit the kernel's int arithmetic, AOV planes included.
  if (count > std::size_t(std::numeric_limits<int>::max()) / 16) {
    throw Error("gbuffer: " + std::to_string(count) + " pixels is more than one shade handles");
  }
}

// The scene as the kernel reads it: lights of zero intensity dropped (they add nothing,
// not even ambient), the ambient intensity summed once in double, and every intensity
// scaled by the power of two 2^-intensity_exponent that brings the largest channel sum
// near 1. The kernel scales its results back with ldexp, so sums of intensities near
// the float maximum do not overflow on the way, tiny ones do not go subnormal, and the
// scaling itself is exact.
struct PackedScene {
  std::vector<float> lights;
  std::vector<float> shapes;  // spot cones and attenuation, kShapeStride per light
  std::vector<float> materials;
  std::vector<Light> kept_lights;  // those of non-zero intensity, in kernel order
  int intensity_exponent = 0;
  // Scaled like the lights: the sum of I_m per channel, then the largest I_m of any light
  // and channel (the kernel's bound on a lobe's error before its light loop).
  double ambient_intensity[4] = {0, 0, 0, 0};
};

// What skipping lobes needs of material `m` in `mode` where no colour pass changes its ka
// or ks (the kernel's MATERIAL_LOBE_LIMITS; with such a pass each pixel computes the same
// from its own coefficients): the cosine limit, below which cos(theta_r)^alpha <
// floor x min_c(ka_c / ks_c) (lowered by 1e-4 as the kernel's own estimate is, so that no
// lobe above the floor is skipped); the lobe's largest share of the pixel,
// max_c ks_c / (ka_c sum I_c), in float as the kernel forms it (precise); and whether the
// rescue's test can ever pass: alpha 3e-8 g peak share > budget with twice the largest
// g(s) = sqrt(s) (1 - s)^(alpha - 1) and the brightest light (precise). `ambient` is
// PackedScene::ambient_intensity.
std::array<float, 3> lobe_limits_of(const Material& m, Mode mode, const double ambient[4]) {
  float ambient_over_specular = std::numeric_limits<float>::infinity(), share = 0;
  for (int c = 0; c < 3; ++c) {
    if (m.specular[c] > 0) {
      ambient_over_specular = std::fmin(ambient_over_specular, m.ambient[c] / m.specular[c]);
    }
    share = std::fmax(share, m.specular[c] / (m.ambient[c] * float(ambient[c])));
  }
  const double alpha = m.shininess;
  const float floor = mode == Mode::fast ? PHONGCL_FAST_LOBE_FLOOR : PHONGCL_PRECISE_LOBE_FLOOR;
  double cos_limit = 0;  // the reference evaluates every lobe
  if (mode != Mode::reference && alpha > 0) {
    const double exponent = std::log2(double(floor * ambient_over_specular)) / alpha;
    cos_limit = (1 - 1e-4) * std::exp2(std::fmin(exponent, 0.0));
  }
  if (mode != Mode::precise) return {float(cos_limit), 0.0f, 0.0f};
  const double peak_s = 1 / std::max(2 * alpha - 1, 1.0);
  const double peak_g = alpha < 1    ? std::numeric_limits<double>::infinity()
                        : alpha == 1 ? 1.0
                                     : std::sqrt(peak_s) * std::pow(1 - peak_s, alpha - 1);
  const bool rescue =
      2 * alpha * 3e-8 * peak_g * ambient[3] * double(share) > PHONGCL_PRECISE_LOBE_BUDGET;
  return {float(cos_limit), share, rescue ? 1.0f : 0.0f};
}

PackedScene pack_scene(const Scene& scene, Mode mode) {
  PackedScene packed;
  double total[3] = {0, 0, 0};
  for (const Light& light : scene.lights) {
    for (int c = 0; c < 3; ++c) total[c] += light.intensity[c];
  }
  const double largest = std::max({total[0], total[1], total[2]});
  packed.intensity_exponent = largest > 0 ? std::ilogb(largest) : 0;
  // Reserved: a million lights grown by doubling were copied and faulted in again and again.
  packed.lights.reserve(scene.lights.size() * kLightStride);
  packed.shapes.reserve(scene.lights.size() * kShapeStride);
  packed.kept_lights.reserve(scene.lights.size());
  for (const Light& light : scene.lights) {
    if (light.intensity[0] == 0 && light.intensity[1] == 0 && light.intensity[2] == 0) continue;
    float scaled[3];
    for (int c = 0; c < 3; ++c) {
      const double intensity = std::ldexp(double(light.intensity[c]), -packed.intensity_exponent);
      scaled[c] = static_cast<float>(intensity);
      packed.ambient_intensity[c] += intensity;
      packed.ambient_intensity[3] = std::max(packed.ambient_intensity[3], intensity);
    }
    const bool directional = light.type == LightType::directional;
    const Vec3& where = directional ? light.direction : light.position;
    int flags = directional ? PHONGCL_LIGHT_DIRECTIONAL : 0;
    if (light.type == LightType::spot) flags |= PHONGCL_LIGHT_SPOT;
    if (!directional && light.has_attenuation()) flags |= PHONGCL_LIGHT_ATTENUATED;
    packed.lights.insert(packed.lights.end(), {where[0], where[1], where[2], scaled[0], scaled[1],
                                               scaled[2], light.range, float(flags)});
    // 1 - cos(angle) = 2 sin^2(angle / 2) in double: exact enough for narrow cones too.
    auto one_minus_cos = [](double angle) { return 2 * std::pow(std::sin(angle / 2), 2); };
    const double outer = one_minus_cos(light.outer_cone_angle);
    const double scale = 1 / std::max(1e-3, outer - one_minus_cos(light.inner_cone_angle));
    const float outer_hi = float(outer), scale_hi = float(scale);
    packed.shapes.insert(
        packed.shapes.end(),
        {light.direction[0], light.direction[1], light.direction[2], outer_hi,
         float(outer - outer_hi), scale_hi, light.attenuation[0], light.attenuation[1],
         light.attenuation[2], float(scale - scale_hi), 0.0f, 0.0f});
    packed.kept_lights.push_back(light);
  }
  if (packed.lights.empty()) {  // no zero-size buffers
    packed.lights.resize(kLightStride);
    packed.shapes.resize(kShapeStride);
  }
  packed.materials.reserve(scene.materials.size() * kMaterialStride);
  for (const Material& m : scene.materials) {
    const std::array<float, 3> limits = lobe_limits_of(m, mode, packed.ambient_intensity);
    packed.materials.insert(packed.materials.end(),
                            {m.ambient[0], m.ambient[1], m.ambient[2], m.diffuse[0], m.diffuse[1],
                             m.diffuse[2], m.specular[0], m.specular[1], m.specular[2], m.shininess,
                             limits[0], limits[1], limits[2], 0.0f, 0.0f, 0.0f});
  }
  return packed;
}

// The per-pixel factors of ka, kd and ks (in kPassKinds' order) from the colour passes the
// materials name: where every material names the same pass, that pass's planes in the
// G-buffer; else planes composed here, a pixel's value from its material's pass or 1.
// The kernel reads composed planes in place (zero-copy) until the shade ends, so the job
// owns them (moving a vector keeps its memory); `planes` is for the upload only.
struct ColourFactors {
  bool used[3] = {false, false, false};
  const std::vector<float>* planes[3][3] = {};  // [kind][channel]
  std::vector<float> composed[3][3];

  bool any() const { return used[0] || used[1] || used[2]; }
  int kinds() const { return int(used[0]) + int(used[1]) + int(used[2]); }
};

void find_colour_factors(const GBuffer& gbuffer, const Scene& scene, ColourFactors& factors) {
  const std::size_t count = gbuffer.pixel_count();
  for (int kind = 0; kind < 3; ++kind) {
    if (!any_pass_of_kind(scene, kPassKinds[kind])) continue;
    factors.used[kind] = true;
    // Each material's pass planes, null where it names none.
    std::vector<const GBuffer::ColourPass*> passes(scene.materials.size(), nullptr);
    for (std::size_t m = 0; m < scene.materials.size(); ++m) {
      const std::string& name = scene.materials[m].*kPassKinds[kind].pass;
      if (name.empty()) continue;
      const auto found = gbuffer.colour_passes.find(name);
      if (found == gbuffer.colour_passes.end()) {
        throw Error(gbuffer.name + ": no colour pass '" + name + "', which materials[" +
                    std::to_string(m) + "]." + kPassKinds[kind].scene_key + " names");
      }
      passes[m] = &found->second;
    }
    const bool shared =
        std::all_of(passes.begin(), passes.end(), [&](auto* pass) { return pass == passes[0]; });
    for (int c = 0; c < 3; ++c) {
      auto plane_of = [c](const GBuffer::ColourPass* pass) {
        return c == 0 ? &pass->r : c == 1 ? &pass->g : &pass->b;
      };
      if (shared) {
        factors.planes[kind][c] = plane_of(passes[0]);
        continue;
      }
      std::vector<float>& plane = factors.composed[kind][c];
      plane.assign(count, 1.0f);
      for (std::size_t i = 0; i < count; ++i) {
        const int32_t m = gbuffer.material.empty() ? 0 : gbuffer.material[i];
        if (m >= 0 && passes[std::size_t(m)] != nullptr) {
          plane[i] = (*plane_of(passes[std::size_t(m)]))[i];
        }
      }
      factors.planes[kind][c] = &plane;
    }
  }
}

}  // namespace

struct Context::Impl {
  cl::Device device;
  cl::Context context;
  DeviceInfo info;
  // What each mode runs with (phongcl/tuning.hpp); read by every shade, replaced by
  // use_settings, both under settings_mutex.
  DeviceSettings settings;
  mutable std::mutex settings_mutex;
  std::optional<QueuePool> queues;  // a queue per concurrent shade: threads may share a Context

  // Device buffers of one shade, padded to whole vectors.
  struct Job {
    std::size_t pixel_count = 0;
    std::size_t padded_count = 0;
    std::size_t channel_count = 0;
    std::size_t row_stride = 0;  // pixels per row on the device: width padded to vectors
    cl::Buffer position[3], normal[3], material, lights, shapes, materials, ambient, out;
    cl::Buffer colour_factors[3][3];  // [kind][channel]; job.lights where unused
    ColourFactors factors;
    cl::Buffer tile_light_offsets, tile_lights;
    TileLights tiles;
    bool light_count_aov = false;  // add a "lightcount" plane on the host
    KernelSettings settings;       // the mode's, taken when the shade starts
    std::size_t work_group_size = 1;
    bool zero_copy = false;  // the buffers are the caller's G-buffer and `image`
    Image image;             // the output, allocated before the kernel runs
    cl::Kernel kernel;
  };

  // A shade's host part, stage by stage: prepare() checks the inputs, lays out the job
  // (row padding, zero-copy), packs the scene, culls lights per tile, builds (or finds)
  // the program, uploads, allocates the output and binds the kernel's arguments.
  // `reuse`: an image whose memory the output may take over (see Context::shade); `stats`,
  // where not null, gets the pairs and the cull and build times.
  Job prepare(const cl::CommandQueue& queue, const GBuffer& gbuffer, const Scene& scene,
              const ShadeOptions& options, Image reuse = {}, ShadeStats* stats = nullptr);
  void validate(const GBuffer& gbuffer, const Scene& scene, Mode mode) const;
  // Rows per band where one shade's buffers would not fit the device (a buffer larger than
  // CL_DEVICE_MAX_MEM_ALLOC_SIZE, or more than its memory), in whole band steps
  // (bands.hpp); the G-buffer's height where they fit.
  int rows_per_band(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options) const;
  // Shades bands of `band_rows` rows one after another into `image`: bit-identical to one
  // shade (docs/model.md); returns the statistics summed.
  ShadeStats shade_in_bands(Context& owner, const GBuffer& gbuffer, const Scene& scene,
                            const ShadeOptions& options, Image& image, int band_rows) const;
  // Throws Error before anything is allocated where the shade's buffers would not fit the
  // device: one larger than CL_DEVICE_MAX_MEM_ALLOC_SIZE, or all of them together larger
  // than its global memory.
  void check_device_memory(const Job& job, const GBuffer& gbuffer, const PackedScene& packed) const;
  KernelSettings settings_for_mode(Mode mode) const {
    std::lock_guard<std::mutex> lock(settings_mutex);
    return settings_of(settings, mode);
  }
  Job lay_out(const GBuffer& gbuffer, const ShadeOptions& options) const;
  void build(Job& job, const KernelConfig& config, ShadeStats* stats) const;
  void upload(const cl::CommandQueue& queue, Job& job, const GBuffer& gbuffer,
              const PackedScene& packed, Mode mode) const;
  void bind_arguments(Job& job, const PackedScene& packed, const Scene& scene) const;
  cl::Event enqueue(const cl::CommandQueue& queue, const Job& job) const;
  // Moves the image out of `job` (once), with its pixels from the device.
  Image read_back(const cl::CommandQueue& queue, Job& job) const;
};

namespace {

// The output image of a shade, every plane allocated (in `image`'s memory where it has
// room), the "lightcount" plane filled in.
Image output_image(const GBuffer& gbuffer, bool aov, const TileLights* light_counts, Image image) {
  image.width = gbuffer.width;
  image.height = gbuffer.height;
  image.channels = output_channels(aov);
  if (light_counts != nullptr) image.channels.push_back("lightcount");
  image.planes.resize(image.channels.size() * gbuffer.pixel_count());
  if (light_counts != nullptr && gbuffer.pixel_count() > 0) {
    float* counts = image.plane(image.channels.size() - 1);
    for (int y = 0; y < gbuffer.height; ++y) {
      for (int x = 0; x < gbuffer.width; ++x) {
        counts[std::size_t(y) * std::size_t(gbuffer.width) + std::size_t(x)] =
            float(light_counts->count(light_counts->tile_of(x, y)));
      }
    }
  }
  return image;
}

}  // namespace

void Context::Impl::validate(const GBuffer& gbuffer, const Scene& scene, Mode mode) const {
  validate_gbuffer_shape(gbuffer);
  validate_scene(scene);
  validate_material_indices(gbuffer, scene.materials.size());
  if (mode == Mode::reference && !info.has_fp64) {
    throw Error("mode reference needs double precision (cl_khr_fp64), which device " +
                std::to_string(info.index) + " (" + info.name + ") does not have");
  }
}

int Context::Impl::rows_per_band(const GBuffer& gbuffer, const Scene& scene,
                                 const ShadeOptions& options) const {
  if (gbuffer.height <= detail::band_row_step() || !gbuffer.planes_match_size()) {
    return gbuffer.height;
  }
  return detail::rows_that_fit(gbuffer.height,
                               padded_row_pixels(gbuffer.width, settings_for_mode(options.mode)),
                               output_channels(options.aov).size(), colour_pass_kinds(scene),
                               info.max_allocation_bytes, info.global_memory_bytes);
}

ShadeStats Context::Impl::shade_in_bands(Context& owner, const GBuffer& gbuffer, const Scene& scene,
                                         const ShadeOptions& options, Image& image,
                                         int band_rows) const {
  // Each band's shade validates it, naming pixels by their row in the frame.
  ShadeStats stats;
  Image band_image;
  for (const RowBand& band : detail::bands_of(gbuffer.height, band_rows)) {
    const ShadeStats band_stats =
        owner.shade(gbuffer.rows(band.first_row, band.rows), scene, options, band_image);
    detail::paste_band(band_image, band, gbuffer.width, gbuffer.height, image);
    detail::add_sequential_band(stats, band_stats);
  }
  return stats;
}

void Context::Impl::check_device_memory(const Job& job, const GBuffer& gbuffer,
                                        const PackedScene& packed) const {
  const detail::PlaneBytes planes =
      detail::plane_bytes(job.padded_count, job.channel_count, job.factors.kinds());
  const std::uint64_t output = planes.output;
  const std::uint64_t scene_bytes =
      (packed.lights.size() + packed.shapes.size() + packed.materials.size()) * sizeof(float);
  const std::uint64_t lists =
      (job.tiles.offsets.size() + job.tiles.lights.size() + 1) * sizeof(int32_t);
  // Zero-copy buffers are the host's memory: a CPU device allocates nothing for them.
  const std::uint64_t total = (job.zero_copy ? 0 : planes.all) + scene_bytes + lists;
  auto mib = [](std::uint64_t bytes) {
    return std::to_string((bytes + (1 << 20) - 1) >> 20) + " MiB";
  };
  const std::string where = gbuffer.name + " (" + std::to_string(gbuffer.width) + " x " +
                            std::to_string(gbuffer.height) + ")";
  if (info.max_allocation_bytes > 0 && output > info.max_allocation_bytes) {
    throw Error(where + ": the output needs one device buffer of " + mib(output) +
                ", more than device " + std::to_string(info.index) + "'s largest (" +
                mib(info.max_allocation_bytes) +
                ", CL_DEVICE_MAX_MEM_ALLOC_SIZE); shade it in bands of rows (DeviceGroup)");
  }
  if (info.global_memory_bytes > 0 && total > info.global_memory_bytes) {
    throw Error(where + ": the shade needs " + mib(total) + " of device memory, more than device " +
                std::to_string(info.index) + " has (" + mib(info.global_memory_bytes) + ")");
  }
}

Context::Impl::Job Context::Impl::lay_out(const GBuffer& gbuffer,
                                          const ShadeOptions& options) const {
  Job job;
  job.settings = settings_for_mode(options.mode);
  job.pixel_count = gbuffer.pixel_count();
  job.row_stride = padded_row_pixels(gbuffer.width, job.settings);
  job.padded_count = job.row_stride * std::size_t(gbuffer.height);
  job.channel_count = output_channels(options.aov).size();
  job.light_count_aov = options.light_count_aov;
  // Without padding, the host's planes are laid out as the kernel reads and writes them; on a
  // CPU device, buffers over them are the same memory (no copy at all on PoCL).
  job.zero_copy = options.zero_copy && info.is_cpu && job.row_stride == std::size_t(gbuffer.width);
  return job;
}

void Context::Impl::build(Job& job, const KernelConfig& config, ShadeStats* stats) const {
  const auto build_start = std::chrono::steady_clock::now();
  cl::Program program = cached_program(device, kernels::phong_source, config.build_options);
  if (stats != nullptr) {
    stats->seconds_build =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
  }
  job.kernel = cl::Kernel(program, "shade");
  job.work_group_size = std::min(std::size_t(job.settings.work_group_size),
                                 job.kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(device));
}

// The G-buffer's planes (copied, or used in place where zero_copy), the tile lists and the
// packed scene to the device, and the output buffer over job.image (allocated first).
void Context::Impl::upload(const cl::CommandQueue& queue, Job& job, const GBuffer& gbuffer,
                           const PackedScene& packed, Mode mode) const {
  const ColourFactors& factors = job.factors;
  const std::size_t plane_bytes = job.padded_count * sizeof(float);
  // Rows go to the device padded to whole vectors; padding pixels are background.
  const std::array<cl::size_type, 3> origin{0, 0, 0};
  const std::array<cl::size_type, 3> region{std::size_t(gbuffer.width) * sizeof(float),
                                            std::size_t(gbuffer.height), 1};
  auto upload_rows = [&](const cl::Buffer& buffer, const void* rows, auto padding) {
    if (job.row_stride != std::size_t(gbuffer.width)) {
      queue.enqueueFillBuffer(buffer, padding, 0, plane_bytes);
    }
    queue.enqueueWriteBufferRect(buffer, CL_FALSE, origin, origin, region,
                                 job.row_stride * sizeof(float), 0,
                                 std::size_t(gbuffer.width) * sizeof(float), 0, rows);
  };
  auto upload_plane = [&](const std::vector<float>& plane) {
    if (job.zero_copy) {  // the kernel only reads it
      return cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, plane_bytes,
                        const_cast<float*>(plane.data()));
    }
    cl::Buffer buffer(context, CL_MEM_READ_ONLY, plane_bytes);
    upload_rows(buffer, plane.data(), std::numeric_limits<float>::quiet_NaN());
    return buffer;
  };
  auto copy_to_device = [&](const void* data, std::size_t bytes) {
    return cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes,
                      const_cast<void*>(data));
  };
  job.position[0] = upload_plane(gbuffer.position_x);
  job.position[1] = upload_plane(gbuffer.position_y);
  job.position[2] = upload_plane(gbuffer.position_z);
  job.normal[0] = upload_plane(gbuffer.normal_x);
  job.normal[1] = upload_plane(gbuffer.normal_y);
  job.normal[2] = upload_plane(gbuffer.normal_z);

  if (gbuffer.material.empty()) {
    // The kernel reads no material plane (-DNO_MATERIAL_PLANE): a placeholder, and no fill
    // command before every shade.
    const int32_t unread = 0;
    job.material = copy_to_device(&unread, sizeof unread);
  } else if (job.zero_copy) {
    job.material = cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, plane_bytes,
                              const_cast<int32_t*>(gbuffer.material.data()));
  } else {
    job.material = cl::Buffer(context, CL_MEM_READ_ONLY, plane_bytes);  // int32 = float size
    upload_rows(job.material, gbuffer.material.data(), int32_t{-1});
  }
  job.tile_light_offsets =
      copy_to_device(job.tiles.offsets.data(), job.tiles.offsets.size() * sizeof(int32_t));
  // One unused entry keeps the buffer non-empty when every light is culled.
  job.tiles.lights.push_back(0);
  job.tile_lights =
      copy_to_device(job.tiles.lights.data(), job.tiles.lights.size() * sizeof(int32_t));
  job.tiles.lights.pop_back();

  job.lights = copy_to_device(packed.lights.data(), packed.lights.size() * sizeof(float));
  job.shapes = copy_to_device(packed.shapes.data(), packed.shapes.size() * sizeof(float));
  for (int kind = 0; kind < 3; ++kind) {
    for (int c = 0; c < 3; ++c) {
      job.colour_factors[kind][c] =
          factors.used[kind] ? upload_plane(*factors.planes[kind][c]) : job.lights;
    }
  }
  job.materials = copy_to_device(packed.materials.data(), packed.materials.size() * sizeof(float));
  if (mode == Mode::reference) {  // the kernel's `real`
    job.ambient = copy_to_device(packed.ambient_intensity, sizeof(packed.ambient_intensity));
  } else {
    float ambient[4];
    for (int c = 0; c < 4; ++c) ambient[c] = static_cast<float>(packed.ambient_intensity[c]);
    job.ambient = copy_to_device(ambient, sizeof(ambient));
  }
  if (job.zero_copy) {  // the colour and AOV planes come first in image.planes
    job.out = cl::Buffer(context, CL_MEM_WRITE_ONLY | CL_MEM_USE_HOST_PTR,
                         job.channel_count * plane_bytes, job.image.planes.data());
  } else {
    job.out = cl::Buffer(context, CL_MEM_WRITE_ONLY, job.channel_count * plane_bytes);
  }
}

// Every argument by its name (kernel_arguments.hpp).
void Context::Impl::bind_arguments(Job& job, const PackedScene& packed, const Scene& scene) const {
  cl::Kernel& k = job.kernel;
  k.setArg(kPositionX, job.position[0]);
  k.setArg(kPositionY, job.position[1]);
  k.setArg(kPositionZ, job.position[2]);
  k.setArg(kNormalX, job.normal[0]);
  k.setArg(kNormalY, job.normal[1]);
  k.setArg(kNormalZ, job.normal[2]);
  k.setArg(kMaterialIndex, job.material);
  for (int kind = 0; kind < 3; ++kind) {
    for (int c = 0; c < 3; ++c) k.setArg(kPassKinds[kind].planes[c], job.colour_factors[kind][c]);
  }
  k.setArg(kLights, job.lights);
  k.setArg(kLightShapes, job.shapes);
  k.setArg(kTileLightOffsets, job.tile_light_offsets);
  k.setArg(kTileLights, job.tile_lights);
  k.setArg(kRowVectors,
           static_cast<cl_int>(job.row_stride / std::size_t(job.settings.pixels_per_work_item)));
  k.setArg(kTilesX, cl_int{job.tiles.tiles_x});
  k.setArg(kTileShift, cl_int{job.tiles.tile_shift});
  k.setArg(kTileRowsShift, cl_int{job.tiles.tile_rows_shift});
  k.setArg(kMaterials, job.materials);
  k.setArg(kAmbientIntensity, job.ambient);
  k.setArg(kIntensityExponent, cl_int{packed.intensity_exponent});
  k.setArg(kObserverX, scene.observer[0]);
  k.setArg(kObserverY, scene.observer[1]);
  k.setArg(kObserverZ, scene.observer[2]);
  k.setArg(kBackgroundR, scene.background[0]);
  k.setArg(kBackgroundG, scene.background[1]);
  k.setArg(kBackgroundB, scene.background[2]);
  k.setArg(kOut, job.out);
  k.setArg(kPlaneStride, static_cast<cl_int>(job.padded_count));
}

Context::Impl::Job Context::Impl::prepare(const cl::CommandQueue& queue, const GBuffer& gbuffer,
                                          const Scene& scene, const ShadeOptions& options,
                                          Image reuse, ShadeStats* stats) {
  validate(gbuffer, scene, options.mode);
  Job job = lay_out(gbuffer, options);
  if (job.pixel_count == 0) {  // no tiles: the "lightcount" plane, if asked for, is empty
    job.image = output_image(gbuffer, options.aov, job.light_count_aov ? &job.tiles : nullptr,
                             std::move(reuse));
    return job;
  }
  const PackedScene packed = pack_scene(scene, options.mode);
  find_colour_factors(gbuffer, scene, job.factors);

  const auto cull_start = std::chrono::steady_clock::now();
  // The tolerance's bounds come from the materials' coefficients, which colour passes
  // change per pixel: with passes, only the skips that change nothing.
  job.tiles = build_tile_lights(gbuffer, packed.kept_lights, scene.materials,
                                job.factors.any() ? 0.0 : options.tolerance, options.culling,
                                stats != nullptr);
  if (stats != nullptr) {
    stats->pairs_total = job.tiles.pairs_total;
    stats->pairs_evaluated = job.tiles.pairs_evaluated;
    // 0: not culled, the whole image one tile (see Culling).
    const bool culled = job.tiles.tiles_x * job.tiles.tiles_y > 1;
    stats->tile_size = culled ? 1 << job.tiles.tile_shift : 0;
    stats->tile_rows = culled ? 1 << job.tiles.tile_rows_shift : 0;
    stats->seconds_cull =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - cull_start).count();
  }

  check_device_memory(job, gbuffer, packed);
  try {
    // The program first: if its build fails, no upload from the caller's memory is left
    // in flight behind the exception.
    build(job,
          configure_kernel(options.mode, options.aov, !gbuffer.material.empty(), scene,
                           packed.kept_lights, info, job.settings),
          stats);
    job.image = output_image(gbuffer, options.aov, job.light_count_aov ? &job.tiles : nullptr,
                             std::move(reuse));
    upload(queue, job, gbuffer, packed, options.mode);
    bind_arguments(job, packed, scene);
  } catch (const cl::Error& error) {
    try {
      queue.finish();  // uploads read the caller's G-buffer: let none outlive this call
    } catch (const cl::Error&) {
      // the first error is the one to report
    }
    rethrow_opencl(error, "preparing the shade");
  }
  return job;
}

cl::Event Context::Impl::enqueue(const cl::CommandQueue& queue, const Job& job) const {
  cl::Event done;
  if (job.pixel_count == 0) return done;
  try {
    // Work-groups of the device's size (see settings_of), the global size rounded up to whole
    // groups; the kernel idles the extra work-items.
    const std::size_t work_items =
        job.padded_count / std::size_t(job.settings.pixels_per_work_item);
    const std::size_t group = job.work_group_size;
    queue.enqueueNDRangeKernel(job.kernel, cl::NullRange,
                               cl::NDRange((work_items + group - 1) / group * group),
                               cl::NDRange(group), nullptr, &done);
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "running the shading kernel");
  }
  return done;
}

Image Context::Impl::read_back(const cl::CommandQueue& queue, Job& job) const {
  Image image = std::move(job.image);
  if (job.pixel_count == 0) return image;
  try {
    if (job.zero_copy) {
      // The kernel wrote into image.planes; mapping is what makes that visible to the host
      // in OpenCL's memory model (and costs nothing on a CPU device).
      const std::size_t bytes = job.channel_count * job.padded_count * sizeof(float);
      void* mapped = queue.enqueueMapBuffer(job.out, CL_TRUE, CL_MAP_READ, 0, bytes);
      queue.enqueueUnmapMemObject(job.out, mapped);
    } else {
      const std::array<cl::size_type, 3> host_origin{0, 0, 0};
      const std::array<cl::size_type, 3> region{std::size_t(image.width) * sizeof(float),
                                                std::size_t(image.height), 1};
      for (std::size_t c = 0; c < job.channel_count; ++c) {
        // Plane c starts c * height padded rows into the buffer.
        const std::array<cl::size_type, 3> buffer_origin{0, c * std::size_t(image.height), 0};
        queue.enqueueReadBufferRect(job.out, CL_FALSE, buffer_origin, host_origin, region,
                                    job.row_stride * sizeof(float), 0,
                                    std::size_t(image.width) * sizeof(float), 0, image.plane(c));
      }
    }
    queue.finish();
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "reading the shaded image");
  }
  return image;
}

Context::Context() : Context(default_device_index()) {}

Context::Context(const std::string& device_name) : Context(device_index(device_name)) {}

Context::Context(int device_index) : impl_(std::make_unique<Impl>()) {
  std::vector<cl::Device> devices = all_opencl_devices();
  if (device_index < 0 || std::size_t(device_index) >= devices.size()) {
    throw Error("device " + std::to_string(device_index) + " does not exist (there are " +
                std::to_string(devices.size()) + "; list_devices() lists them)");
  }
  impl_->device = devices[std::size_t(device_index)];
  impl_->info = describe_device(devices, device_index);
  impl_->settings = settings_for(impl_->info);
  impl_->context = shared_context(impl_->device);
  impl_->queues.emplace(impl_->context, impl_->device);
}

Context::~Context() = default;
Context::Context(Context&&) noexcept = default;
Context& Context::operator=(Context&&) noexcept = default;

const DeviceInfo& Context::device() const { return impl_->info; }

DeviceSettings Context::settings() const {
  std::lock_guard<std::mutex> lock(impl_->settings_mutex);
  return impl_->settings;
}

void Context::use_settings(const DeviceSettings& settings) {
  std::lock_guard<std::mutex> lock(impl_->settings_mutex);
  impl_->settings = settings;
}

Image Context::shade(const GBuffer& gbuffer, const Scene& scene, Mode mode) {
  ShadeOptions options;
  options.mode = mode;
  return shade(gbuffer, scene, options);
}

Image Context::shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options) {
  Image image;
  shade(gbuffer, scene, options, image);
  return image;
}

ShadeStats Context::shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options,
                          Image& image) {
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  const Clock::time_point shade_start = Clock::now();
  ShadeStats stats;
  const int band_rows = impl_->rows_per_band(gbuffer, scene, options);
  if (band_rows < gbuffer.height) {
    stats = impl_->shade_in_bands(*this, gbuffer, scene, options, image, band_rows);
    stats.seconds_shade = seconds_since(shade_start);
    return stats;
  }
  QueuePool::Lease lease = impl_->queues->lend();
  if (!options.collect_stats) {
    Impl::Job job = impl_->prepare(lease.queue(), gbuffer, scene, options, std::move(image));
    impl_->enqueue(lease.queue(), job);
    image = impl_->read_back(lease.queue(), job);
    stats.seconds_shade = seconds_since(shade_start);
    return stats;
  }
  // With statistics, each stage is waited for so that it can be timed on its own.
  const Clock::time_point upload_start = Clock::now();
  Impl::Job job = impl_->prepare(lease.queue(), gbuffer, scene, options, std::move(image), &stats);
  try {
    lease.queue().finish();
    stats.seconds_upload = seconds_since(upload_start) - stats.seconds_cull - stats.seconds_build;
    cl::Event done = impl_->enqueue(lease.queue(), job);
    if (job.pixel_count > 0) {
      done.wait();
      stats.seconds_kernel = kernel_seconds(done);
    }
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "running the shading kernel");
  }
  const Clock::time_point read_start = Clock::now();
  image = impl_->read_back(lease.queue(), job);
  stats.seconds_read_back = seconds_since(read_start);
  stats.seconds_shade = seconds_since(shade_start);
  return stats;
}

// Context::Impl is private: detail::time_kernel reaches it through this friend.
struct detail::ContextAccess {
  static Context::Impl& impl(Context& context) { return *context.impl_; }
};

std::vector<double> detail::time_kernel(Context& context, const GBuffer& gbuffer,
                                        const Scene& scene, const ShadeOptions& options, int repeat,
                                        Image* result) {
  auto& impl = ContextAccess::impl(context);
  QueuePool::Lease lease = impl.queues->lend();
  auto job = impl.prepare(lease.queue(), gbuffer, scene, options);
  std::vector<double> seconds;
  try {
    lease.queue().finish();  // uploads are not part of the kernel time
    for (int run = 0; run < repeat; ++run) {
      cl::Event done = impl.enqueue(lease.queue(), job);
      if (job.pixel_count == 0) {
        seconds.push_back(0);
        continue;
      }
      done.wait();
      seconds.push_back(kernel_seconds(done));
    }
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "timing the shading kernel");
  }
  if (result != nullptr) *result = impl.read_back(lease.queue(), job);
  return seconds;
}

}  // namespace phongcl
