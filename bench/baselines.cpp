// Compiled with -O3 -march=native -ffast-math -fopenmp (bench/CMakeLists.txt). Both loops
// are built from the same per-pixel functions, so they compute the same thing.
#include "baselines.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <phongcl/error.hpp>
#include <type_traits>
#include <vector>

namespace phongcl::bench {
namespace {

// What a pixel needs from its material, with the light-independent work done once: the
// ambient part is ka * (sum of intensities) for every pixel (docs/model.md).
struct MaterialTerms {
  float ambient[3];
  float diffuse[3];
  float specular[3];
  float shininess;
};

struct ShadingInputs {
  const GBuffer& gbuffer;
  const Scene& scene;
  std::vector<MaterialTerms> materials;
  float *red, *green, *blue;
};

ShadingInputs gather_inputs(const GBuffer& gbuffer, const Scene& scene, Image& out) {
  if (out.width != gbuffer.width || out.height != gbuffer.height || out.channels.size() != 3) {
    throw Error("baseline: the output must be an R, G, B image of the G-buffer's size");
  }
  double intensity_sum[3] = {0, 0, 0};
  for (const Light& light : scene.lights) {
    for (int c = 0; c < 3; ++c) intensity_sum[c] += light.intensity[c];
  }
  std::vector<MaterialTerms> materials;
  for (const Material& material : scene.materials) {
    MaterialTerms terms{};
    for (int c = 0; c < 3; ++c) {
      terms.ambient[c] = float(material.ambient[c] * intensity_sum[c]);
      terms.diffuse[c] = material.diffuse[c];
      terms.specular[c] = material.specular[c];
    }
    terms.shininess = material.shininess;
    materials.push_back(terms);
  }
  return {gbuffer, scene, std::move(materials), out.plane(0), out.plane(1), out.plane(2)};
}

// -ffast-math lets the compiler assume there is no NaN or infinity and fold std::isfinite
// to true, so test the exponent bits instead.
inline bool is_finite(float x) {
  std::uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  return (bits & 0x7f800000u) != 0x7f800000u;
}

// A pixel's geometry with the per-pixel work done before the light loop: the unit normal
// n and the unit vector v to the observer.
struct Surface {
  float px, py, pz;
  float nx, ny, nz;
  float vx, vy, vz;
  float alpha;
};

// False for a background pixel (docs/model.md).
inline bool surface_at(const ShadingInputs& in, std::size_t i, Surface& s, int32_t& material) {
  const GBuffer& g = in.gbuffer;
  s.px = g.position_x[i];
  s.py = g.position_y[i];
  s.pz = g.position_z[i];
  const float nx = g.normal_x[i], ny = g.normal_y[i], nz = g.normal_z[i];
  material = g.material.empty() ? 0 : g.material[i];
  const float normal_squared = nx * nx + ny * ny + nz * nz;
  if (!is_finite(s.px) || !is_finite(s.py) || !is_finite(s.pz) || !is_finite(nx) ||
      !is_finite(ny) || !is_finite(nz) || normal_squared == 0 || material < 0) {
    return false;
  }
  const float inv_normal = 1.0f / std::sqrt(normal_squared);
  s.nx = nx * inv_normal;
  s.ny = ny * inv_normal;
  s.nz = nz * inv_normal;
  const Vec3& r = in.scene.observer;
  const float ox = r[0] - s.px, oy = r[1] - s.py, oz = r[2] - s.pz;
  const float observer_squared = ox * ox + oy * oy + oz * oz;
  // An observer at the point leaves v = 0, so cr = 0 and the lobe is 0 for alpha > 0.
  const float inv_observer = observer_squared > 0 ? 1.0f / std::sqrt(observer_squared) : 0.0f;
  s.vx = ox * inv_observer;
  s.vy = oy * inv_observer;
  s.vz = oz * inv_observer;
  s.alpha = in.materials[std::size_t(material)].shininess;
  return true;
}

struct LightWeights {
  float diffuse, specular;  // of the light's intensity in the diffuse and specular sums
};

// What a light's type adds, worked out once per light: the spot's unit axis and cone,
// the attenuation.
struct LightShape {
  bool directional = false, spot = false, attenuated = false;
  float axis[3] = {0, 0, 0};
  float cos_outer = 0, cone_scale = 1;
  float attenuation[3] = {1, 0, 0};
};

inline LightShape shape_of(const Light& light) {
  LightShape shape;
  shape.directional = light.type == LightType::directional;
  shape.spot = light.type == LightType::spot;
  shape.attenuated = !shape.directional && light.has_attenuation();
  const float length =
      std::sqrt(light.direction[0] * light.direction[0] + light.direction[1] * light.direction[1] +
                light.direction[2] * light.direction[2]);
  for (int c = 0; c < 3; ++c) {
    shape.axis[c] = light.direction[c] / length;
    shape.attenuation[c] = light.attenuation[c];
  }
  shape.cos_outer = std::cos(light.outer_cone_angle);
  shape.cone_scale = 1 / std::max(1e-3f, std::cos(light.inner_cone_angle) - shape.cos_outer);
  return shape;
}

// The light-dependent part of docs/model.md for one pixel and one light. The template
// parameters say what the light is, so that each SIMD loop compiles only its own terms
// (a plain point light none of them), as a user writing this loop per light type would.
template <bool Directional, bool Spot, bool Attenuated>
inline LightWeights light_weights(const Surface& s, const Light& light, const LightShape& shape) {
  const bool directional = Directional;
  const float dx = directional ? -shape.axis[0] : light.position[0] - s.px;
  const float dy = directional ? -shape.axis[1] : light.position[1] - s.py;
  const float dz = directional ? -shape.axis[2] : light.position[2] - s.pz;
  const float distance_squared = dx * dx + dy * dy + dz * dz;
  // A light at the point has no direction: cn = 0 leaves it unlit.
  const float inv_distance = distance_squared > 0 ? 1.0f / std::sqrt(distance_squared) : 0.0f;
  const float lx = dx * inv_distance, ly = dy * inv_distance, lz = dz * inv_distance;
  const float cn = s.nx * lx + s.ny * ly + s.nz * lz;
  const float kx = 2 * cn * s.nx - lx, ky = 2 * cn * s.ny - ly, kz = 2 * cn * s.nz - lz;
  const float cr = kx * s.vx + ky * s.vy + kz * s.vz;
  const float lobe = s.alpha == 0 ? 1.0f : std::pow(std::max(cr, 0.0f), s.alpha);
  float falloff = 1;
  if (light.range > 0) {
    const float q = distance_squared * inv_distance / light.range;
    const float w = std::clamp(1 - q * q * q * q, 0.0f, 1.0f);
    falloff = w * w;
  }
  if (Attenuated) {
    const float d = distance_squared * inv_distance;
    falloff /= shape.attenuation[0] + d * (shape.attenuation[1] + d * shape.attenuation[2]);
  }
  if (Spot) {
    const float cd = -(shape.axis[0] * lx + shape.axis[1] * ly + shape.axis[2] * lz);
    const float t = std::clamp((cd - shape.cos_outer) * shape.cone_scale, 0.0f, 1.0f);
    falloff *= t * t;
  }
  return {cn > 0 ? cn * falloff : 0.0f, cn > 0 ? lobe * falloff : 0.0f};
}

// Calls body(std::bool_constant<directional>, <spot>, <attenuated>) for the shape's kind.
template <typename Body>
inline void dispatch_shape(const LightShape& shape, Body body) {
  auto with_attenuation = [&](auto directional, auto spot) {
    if (shape.attenuated) {
      body(directional, spot, std::true_type{});
    } else {
      body(directional, spot, std::false_type{});
    }
  };
  if (shape.directional) {
    with_attenuation(std::true_type{}, std::false_type{});
  } else if (shape.spot) {
    with_attenuation(std::false_type{}, std::true_type{});
  } else {
    with_attenuation(std::false_type{}, std::false_type{});
  }
}

inline LightWeights light_weights(const Surface& s, const Light& light) {
  const LightShape shape = shape_of(light);
  LightWeights weights{};
  dispatch_shape(shape, [&](auto directional, auto spot, auto attenuated) {
    weights = light_weights<decltype(directional)::value, decltype(spot)::value,
                            decltype(attenuated)::value>(s, light, shape);
  });
  return weights;
}

// Sums over lights of weight * intensity, per channel.
struct LightSums {
  float diffuse[3] = {0, 0, 0};
  float specular[3] = {0, 0, 0};

  void add(const LightWeights& w, const Rgb& intensity) {
    for (int c = 0; c < 3; ++c) {
      diffuse[c] += w.diffuse * intensity[c];
      specular[c] += w.specular * intensity[c];
    }
  }
};

inline void store_pixel(const ShadingInputs& in, std::size_t i, bool lit, int32_t material,
                        const LightSums& sums) {
  float* planes[3] = {in.red, in.green, in.blue};
  for (int c = 0; c < 3; ++c) {
    if (!lit) {
      planes[c][i] = in.scene.background[c];
      continue;
    }
    const MaterialTerms& m = in.materials[std::size_t(material)];
    planes[c][i] = m.ambient[c] + m.diffuse[c] * sums.diffuse[c] + m.specular[c] * sums.specular[c];
  }
}

// Pixels shaded together by the OpenMP loop: each light is applied to a block of pixels
// in a SIMD loop, since GCC 12 does not vectorize a pixel loop whose body loops over
// lights (it reports "control flow in loop" for `parallel for simd` around it).
constexpr std::size_t block_size = 64;

}  // namespace

Image make_rgb_image(int width, int height) {
  Image image;
  image.width = width;
  image.height = height;
  image.channels = {"R", "G", "B"};
  image.planes.assign(3 * image.pixel_count(), 0.0f);
  return image;
}

namespace {
// One pixel of the plain loop: its light loop and its store.
inline void shade_pixel(const ShadingInputs& in, const Scene& scene, std::size_t i) {
  Surface surface;
  int32_t material;
  LightSums sums;
  const bool lit = surface_at(in, i, surface, material);
  if (lit) {
    for (const Light& light : scene.lights)
      sums.add(light_weights(surface, light), light.intensity);
  }
  store_pixel(in, i, lit, material, sums);
}
}  // namespace

void shade_baseline_scalar(const GBuffer& gbuffer, const Scene& scene, Image& out) {
  const ShadingInputs in = gather_inputs(gbuffer, scene, out);
  for (std::size_t i = 0; i < gbuffer.pixel_count(); ++i) shade_pixel(in, scene, i);
}

void shade_baseline_openmp_literal(const GBuffer& gbuffer, const Scene& scene, Image& out) {
  const ShadingInputs in = gather_inputs(gbuffer, scene, out);
  const std::ptrdiff_t count = std::ptrdiff_t(gbuffer.pixel_count());
#pragma omp parallel for simd
  for (std::ptrdiff_t i = 0; i < count; ++i) shade_pixel(in, scene, std::size_t(i));
}

void shade_baseline_openmp_simd(const GBuffer& gbuffer, const Scene& scene, Image& out) {
  const ShadingInputs in = gather_inputs(gbuffer, scene, out);
  const std::ptrdiff_t block_count =
      std::ptrdiff_t((gbuffer.pixel_count() + block_size - 1) / block_size);
#pragma omp parallel for schedule(dynamic)
  for (std::ptrdiff_t block = 0; block < block_count; ++block) {
    const std::size_t first = std::size_t(block) * block_size;
    const std::size_t count = std::min(block_size, gbuffer.pixel_count() - first);
    // Structure of arrays, so that the SIMD loop reads and writes consecutive floats.
    float px[block_size], py[block_size], pz[block_size], nx[block_size], ny[block_size],
        nz[block_size], vx[block_size], vy[block_size], vz[block_size], alpha[block_size];
    int32_t materials[block_size];
    bool lit[block_size];
    float diffuse[3][block_size] = {}, specular[3][block_size] = {};
    for (std::size_t j = 0; j < count; ++j) {
      Surface s;
      lit[j] = surface_at(in, first + j, s, materials[j]);
      // Background lanes still run the light loop (SIMD); give them harmless geometry.
      if (!lit[j]) s = {0, 0, 0, 0, 0, 1, 0, 0, 1, 0};
      px[j] = s.px, py[j] = s.py, pz[j] = s.pz, nx[j] = s.nx, ny[j] = s.ny, nz[j] = s.nz;
      vx[j] = s.vx, vy[j] = s.vy, vz[j] = s.vz, alpha[j] = s.alpha;
    }
    // A block of background alone needs no light loop, as a careful user would see.
    if (std::none_of(lit, lit + count, [](bool l) { return l; })) {
      for (std::size_t j = 0; j < count; ++j) store_pixel(in, first + j, false, 0, LightSums{});
      continue;
    }
    for (const Light& light : scene.lights) {
      const LightShape shape = shape_of(light);
      dispatch_shape(shape, [&](auto directional, auto spot, auto attenuated) {
#pragma omp simd
        for (std::size_t j = 0; j < count; ++j) {
          const LightWeights w = light_weights<decltype(directional)::value, decltype(spot)::value,
                                               decltype(attenuated)::value>(
              {px[j], py[j], pz[j], nx[j], ny[j], nz[j], vx[j], vy[j], vz[j], alpha[j]}, light,
              shape);
          for (int c = 0; c < 3; ++c) {
            diffuse[c][j] += w.diffuse * light.intensity[c];
            specular[c][j] += w.specular * light.intensity[c];
          }
        }
      });
    }
    for (std::size_t j = 0; j < count; ++j) {
      LightSums sums;
      for (int c = 0; c < 3; ++c) {
        sums.diffuse[c] = diffuse[c][j];
        sums.specular[c] = specular[c][j];
      }
      store_pixel(in, first + j, lit[j], materials[j], sums);
    }
  }
}

}  // namespace phongcl::bench
