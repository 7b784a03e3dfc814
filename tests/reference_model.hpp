// The textbook Phong model of docs/model.md in double precision on the CPU: the
// independent truth that the tests hold every device mode against. Written for
// clarity, not speed.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <phongcl/types.hpp>
#include <random>

namespace phongcl::testing {

using Vec3d = std::array<double, 3>;

inline Vec3d to_double(const Vec3& v) { return {v[0], v[1], v[2]}; }
inline Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double dot(const Vec3d& a, const Vec3d& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline double length(const Vec3d& v) { return std::hypot(v[0], v[1], v[2]); }
inline Vec3d scale(const Vec3d& v, double s) { return {v[0] * s, v[1] * s, v[2] * s}; }

struct ReferenceParts {
  Vec3d ambient{0, 0, 0}, diffuse{0, 0, 0}, specular{0, 0, 0};
  Vec3d total() const {
    return {ambient[0] + diffuse[0] + specular[0], ambient[1] + diffuse[1] + specular[1],
            ambient[2] + diffuse[2] + specular[2]};
  }
};

inline bool is_background(const Vec3& p, const Vec3& normal, int32_t material) {
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(p[c]) || !std::isfinite(normal[c])) return true;
  }
  return (normal[0] == 0 && normal[1] == 0 && normal[2] == 0) || material < 0;
}

// Per-pixel factors of ka, kd and ks (colour passes), per channel.
struct CoefficientFactors {
  Vec3d ambient{1, 1, 1}, diffuse{1, 1, 1}, specular{1, 1, 1};
};

// One pixel (not background) in double precision.
inline ReferenceParts reference_pixel(const Vec3& position, const Vec3& raw_normal,
                                      const Material& material, const Scene& scene,
                                      const CoefficientFactors& factors = {}) {
  const Vec3d p = to_double(position);
  const Vec3d n = scale(to_double(raw_normal), 1 / length(to_double(raw_normal)));
  const Vec3d to_observer = sub(to_double(scene.observer), p);
  const double observer_distance = length(to_observer);
  ReferenceParts parts;
  for (const Light& light : scene.lights) {
    const bool directional = light.type == LightType::directional;
    // A directional light: l = -direction everywhere (distance: unused but non-zero).
    const Vec3d to_light =
        directional ? scale(to_double(light.direction), -1) : sub(to_double(light.position), p);
    const double distance = length(to_light);
    double diffuse = 0, specular = 0;
    if (distance > 0) {
      const Vec3d l = scale(to_light, 1 / distance);
      const double cn = dot(n, l);
      if (cn > 0) {
        diffuse = cn;
        if (material.shininess == 0) {
          specular = 1;
        } else if (observer_distance > 0) {
          const Vec3d v = scale(to_observer, 1 / observer_distance);
          const Vec3d k = sub(scale(n, 2 * cn), l);
          specular = std::pow(std::max(dot(k, v), 0.0), double(material.shininess));
        }
        double factor = 1;  // w * a * s
        if (light.range > 0) {
          const double q = distance / light.range;
          const double w = std::clamp(1 - q * q * q * q, 0.0, 1.0);
          factor *= w * w;
        }
        if (!directional) {
          const std::array<float, 3>& att = light.attenuation;
          factor /=
              double(att[0]) + double(att[1]) * distance + double(att[2]) * distance * distance;
        }
        if (light.type == LightType::spot) {
          const Vec3d axis =
              scale(to_double(light.direction), 1 / length(to_double(light.direction)));
          const double cd = -dot(axis, l);
          const double cos_outer = std::cos(double(light.outer_cone_angle));
          const double cos_inner = std::cos(double(light.inner_cone_angle));
          const double t =
              std::clamp((cd - cos_outer) / std::max(1e-3, cos_inner - cos_outer), 0.0, 1.0);
          factor *= t * t;
        }
        diffuse *= factor;
        specular *= factor;
      }
    }
    for (int c = 0; c < 3; ++c) {
      parts.ambient[c] += double(material.ambient[c]) * factors.ambient[c] * light.intensity[c];
      parts.diffuse[c] +=
          double(material.diffuse[c]) * factors.diffuse[c] * diffuse * light.intensity[c];
      parts.specular[c] +=
          double(material.specular[c]) * factors.specular[c] * specular * light.intensity[c];
    }
  }
  return parts;
}

// The whole image, with the same channels as Context::shade gives.
inline Image reference_shade(const GBuffer& gbuffer, const Scene& scene, bool aov = false) {
  Image image;
  image.width = gbuffer.width;
  image.height = gbuffer.height;
  image.channels = {"R", "G", "B"};
  if (aov) {
    for (const char* part : {"ambient", "diffuse", "specular"}) {
      for (const char* c : {".R", ".G", ".B"}) image.channels.push_back(std::string(part) + c);
    }
  }
  image.planes.resize(image.channels.size() * gbuffer.pixel_count());
  for (std::size_t i = 0; i < gbuffer.pixel_count(); ++i) {
    const Vec3 p{gbuffer.position_x[i], gbuffer.position_y[i], gbuffer.position_z[i]};
    const Vec3 n{gbuffer.normal_x[i], gbuffer.normal_y[i], gbuffer.normal_z[i]};
    const int32_t m = gbuffer.material.empty() ? 0 : gbuffer.material[i];
    if (is_background(p, n, m)) {
      for (int c = 0; c < 3; ++c) image.plane(std::size_t(c))[i] = scene.background[c];
      continue;  // AOV planes stay 0
    }
    // Colour passes multiply the coefficients per pixel; a non-finite or negative value
    // makes the pixel background.
    const Material& material = scene.materials[std::size_t(m)];
    CoefficientFactors factors;
    bool background = false;
    for (auto [pass, factor] : {std::pair{&material.ambient_pass, &factors.ambient},
                                std::pair{&material.diffuse_pass, &factors.diffuse},
                                std::pair{&material.specular_pass, &factors.specular}}) {
      if (pass->empty()) continue;
      const GBuffer::ColourPass& planes = gbuffer.colour_passes.at(*pass);
      *factor = {planes.r[i], planes.g[i], planes.b[i]};
      for (double value : *factor) background = background || !std::isfinite(value) || value < 0;
    }
    if (background) {
      for (int c = 0; c < 3; ++c) image.plane(std::size_t(c))[i] = scene.background[c];
      continue;
    }
    const ReferenceParts parts = reference_pixel(p, n, material, scene, factors);
    const Vec3d total = parts.total();
    for (std::size_t c = 0; c < 3; ++c) {
      image.plane(c)[i] = float(total[c]);
      if (aov) {
        image.plane(3 + c)[i] = float(parts.ambient[c]);
        image.plane(6 + c)[i] = float(parts.diffuse[c]);
        image.plane(9 + c)[i] = float(parts.specular[c]);
      }
    }
  }
  return image;
}

// A G-buffer of pixels on random surfaces in a box, random unit-ish normals (a few
// deliberately not unit), random materials; a few background pixels.
inline GBuffer random_gbuffer(int width, int height, int material_count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coordinate(-2, 2), unit(-1, 1), length(0.5f, 2);
  std::uniform_int_distribution<int> material(0, material_count - 1), chance(0, 99);
  GBuffer gbuffer(width, height);
  for (std::size_t i = 0; i < gbuffer.pixel_count(); ++i) {
    if (chance(rng) < 3) continue;                   // background
    Vec3 n{unit(rng), unit(rng), unit(rng) + 1.5f};  // mostly facing +z, the observer
    const float s = length(rng) / std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    gbuffer.set_pixel(i, {coordinate(rng), coordinate(rng), 0.3f * coordinate(rng)},
                      {n[0] * s, n[1] * s, n[2] * s}, material(rng));
  }
  return gbuffer;
}

// Materials covering the shininess domain, lights in front of the surfaces (some ranged).
inline Scene random_scene(int light_count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coefficient(0, 0.6f), spread(-4, 4), height(0.5f, 5),
      intensity(0, 1.0f / float(light_count) * 2);
  Scene scene;
  scene.observer = {0.3f, -0.2f, 6};
  scene.background = {0.1f, 0.2f, 0.3f};
  for (float shininess : {0.0f, 1.0f, 24.5f, 32.0f, 256.0f, 1000.0f}) {
    scene.materials.push_back({"m" + std::to_string(shininess),
                               {coefficient(rng), coefficient(rng), coefficient(rng)},
                               {coefficient(rng), coefficient(rng), coefficient(rng)},
                               {coefficient(rng), coefficient(rng), coefficient(rng)},
                               shininess});
  }
  for (int m = 0; m < light_count; ++m) {
    Light light{{spread(rng), spread(rng), height(rng)},
                {intensity(rng), intensity(rng), intensity(rng)},
                m % 4 == 0 ? 1.0f + height(rng) : 0.0f};
    scene.lights.push_back(light);
  }
  return scene;
}

}  // namespace phongcl::testing
