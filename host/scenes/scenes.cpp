#include <cmath>
#include <limits>
#include <optional>
#include <phongcl/scenes.hpp>
#include <random>
#include <vector>

namespace phongcl {
namespace {

struct Sphere {
  Vec3 center;
  float radius;
  int32_t material;
};

struct Hit {
  Vec3 position;
  Vec3 normal;
  int32_t material;
  double distance;
};

Vec3 add(Vec3 a, Vec3 b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 sub(Vec3 a, Vec3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 scale(Vec3 a, float s) { return {a[0] * s, a[1] * s, a[2] * s}; }
float dot(Vec3 a, Vec3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(Vec3 a, Vec3 b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 unit(Vec3 a) { return scale(a, 1.0f / std::sqrt(dot(a, a))); }

std::optional<Hit> hit_sphere(const Sphere& sphere, Vec3 origin, Vec3 direction) {
  const Vec3 offset = sub(origin, sphere.center);
  const float b = dot(offset, direction);
  const float c = dot(offset, offset) - sphere.radius * sphere.radius;
  const float discriminant = b * b - c;
  if (discriminant < 0) return std::nullopt;
  const float t = -b - std::sqrt(discriminant);
  if (t <= 0) return std::nullopt;
  const Vec3 position = add(origin, scale(direction, t));
  return Hit{position, scale(sub(position, sphere.center), 1.0f / sphere.radius), sphere.material,
             t};
}

// Fills the G-buffer pixel by pixel with the nearest hit of a camera ray, if any.
template <typename RayFor, typename Trace>
GBuffer trace_gbuffer(int width, int height, RayFor ray_for, Trace trace) {
  GBuffer gbuffer(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const auto [origin, direction] = ray_for(x, y);
      if (const std::optional<Hit> hit = trace(origin, direction)) {
        gbuffer.set_pixel(std::size_t(y) * std::size_t(width) + std::size_t(x), hit->position,
                          hit->normal, hit->material);
      }
    }
  }
  return gbuffer;
}

std::optional<Hit> nearest(const std::vector<Sphere>& spheres, Vec3 origin, Vec3 direction) {
  std::optional<Hit> best;
  for (const Sphere& sphere : spheres) {
    std::optional<Hit> hit = hit_sphere(sphere, origin, direction);
    if (hit && (!best || hit->distance < best->distance)) best = hit;
  }
  return best;
}

// Uniform in [0, 1) from a generator whose output is specified exactly by the standard,
// so scenes are the same with every standard library.
float uniform(std::mt19937& rng) { return float(rng() >> 8) * 0x1p-24f; }

}  // namespace

SceneAndGBuffer make_demo(int width, int height) {
  SceneAndGBuffer demo;
  Scene& scene = demo.scene;
  scene.observer = {0, 0, 12};
  scene.background = {0.02f, 0.02f, 0.03f};
  scene.lights = {{{-5, 6, 10}, {1, 1, 1}, 0}};
  const Rgb red_ambient{0.5f, 0.12f, 0.12f}, red_diffuse{0.8f, 0.2f, 0.2f};
  const Rgb white_specular{0.8f, 0.8f, 0.8f};
  scene.materials = {
      {"ambient only", red_ambient, {0, 0, 0}, {0, 0, 0}, 32},
      {"diffuse only", {0, 0, 0}, red_diffuse, {0, 0, 0}, 32},
      {"specular only", {0, 0, 0}, {0, 0, 0}, white_specular, 32},
      {"ambient + diffuse + specular", {0.1f, 0.025f, 0.025f}, red_diffuse, white_specular, 32},
  };
  for (float shininess : {0.0f, 1.0f, 4.0f, 16.0f, 64.0f, 256.0f}) {
    scene.materials.push_back({"shininess " + std::to_string(int(shininess)),
                               {0.03f, 0.04f, 0.08f},
                               {0.2f, 0.3f, 0.75f},
                               {0.45f, 0.45f, 0.45f},
                               shininess});
  }

  std::vector<Sphere> spheres;
  for (int i = 0; i < 4; ++i) spheres.push_back({{-3.3f + 2.2f * float(i), 1.25f, 0}, 0.95f, i});
  for (int i = 0; i < 6; ++i) {
    spheres.push_back({{-4.0f + 1.6f * float(i), -1.3f, 0}, 0.72f, 4 + i});
  }
  // Orthographic rays along -z: every sphere is seen round, so the rows line up.
  const float pixel_size = 10.4f / float(width);
  auto ray_for = [&](int x, int y) {
    const Vec3 origin{(float(x) + 0.5f - 0.5f * float(width)) * pixel_size,
                      (0.5f * float(height) - float(y) - 0.5f) * pixel_size, 100.0f};
    return std::pair<Vec3, Vec3>{origin, Vec3{0, 0, -1}};
  };
  demo.gbuffer = trace_gbuffer(width, height, ray_for, [&](Vec3 origin, Vec3 direction) {
    return nearest(spheres, origin, direction);
  });
  return demo;
}

SceneAndGBuffer make_synthetic(const SyntheticOptions& options) {
  SceneAndGBuffer synthetic;
  Scene& scene = synthetic.scene;
  const float size = options.floor_size;
  scene.observer = {0, 0.55f * size, 0.8f * size};
  scene.background = {0, 0, 0};
  scene.materials = {{"synthetic",
                      {0.05f, 0.05f, 0.05f},
                      {0.6f, 0.55f, 0.5f},
                      {0.5f, 0.5f, 0.5f},
                      options.shininess}};

  std::mt19937 rng(options.seed);
  const bool ranged = options.light_range > 0;
  const bool local = ranged || options.light_type == LightType::spot;
  for (int m = 0; m < options.light_count; ++m) {
    Light light;
    light.type = options.light_type;
    light.position = {(uniform(rng) - 0.5f) * size,
                      local ? 0.3f + 2.0f * uniform(rng) : 1.0f + uniform(rng) * size / 3,
                      (uniform(rng) - 0.5f) * size};
    // Unlimited lights share a total intensity of about 2; ranged ones and spots are local.
    const float power = local ? 0.6f : 2.0f / float(std::max(options.light_count, 1));
    light.intensity = {power * (0.5f + uniform(rng)), power * (0.5f + uniform(rng)),
                       power * (0.5f + uniform(rng))};
    if (ranged) light.range = options.light_range * (1.0f + 2.0f * uniform(rng)) / 3.0f;
    if (light.type == LightType::directional) {
      light.direction = {-light.position[0], -light.position[1], -light.position[2]};
    } else {
      light.attenuation = options.attenuation;
    }
    if (light.type == LightType::spot) {
      light.direction = {0.6f * (uniform(rng) - 0.5f), -1, 0.6f * (uniform(rng) - 0.5f)};
      light.outer_cone_angle = options.spot_angle;
      light.inner_cone_angle = 0.7f * options.spot_angle;
    }
    scene.lights.push_back(light);
  }
  if (options.colour_passes) {
    scene.materials[0].diffuse_pass = "DiffCol";
    scene.materials[0].specular_pass = "GlossCol";
  }

  // A 5 x 5 grid of spheres resting on the floor.
  std::vector<Sphere> spheres;
  const float spacing = size / 5, radius = size / 16;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      spheres.push_back({{(float(i) - 2) * spacing, radius, (float(j) - 2) * spacing}, radius, 0});
    }
  }

  // Pinhole camera at the observer looking at the floor's centre, 50 degrees across.
  const Vec3 eye = scene.observer;
  const Vec3 forward = unit(sub(Vec3{0, 0, 0}, eye));
  const Vec3 right = unit(cross(forward, Vec3{0, 1, 0}));
  const Vec3 up = cross(right, forward);
  const float half_width = std::tan(25.0f * 3.14159265f / 180.0f);
  const float aspect = float(options.height) / float(options.width);
  auto ray_for = [&](int x, int y) {
    const float u = (2 * (float(x) + 0.5f) / float(options.width) - 1) * half_width;
    const float v = (1 - 2 * (float(y) + 0.5f) / float(options.height)) * half_width * aspect;
    return std::pair<Vec3, Vec3>{eye, unit(add(forward, add(scale(right, u), scale(up, v))))};
  };
  synthetic.gbuffer =
      trace_gbuffer(options.width, options.height, ray_for, [&](Vec3 origin, Vec3 direction) {
        std::optional<Hit> best = nearest(spheres, origin, direction);
        if (direction[1] < 0) {  // the floor y = 0, within its square
          const float t = -origin[1] / direction[1];
          const Vec3 position = add(origin, scale(direction, t));
          if (std::fabs(position[0]) <= size / 2 && std::fabs(position[2]) <= size / 2 &&
              (!best || t < best->distance)) {
            best = Hit{{position[0], 0, position[2]}, {0, 1, 0}, 0, t};
          }
        }
        return best;
      });
  if (options.colour_passes) {
    // Checkers of 1 x 1 on the floor (white and terracotta), the spheres pale blue; a
    // glossy pass a little weaker on the floor.
    GBuffer& g = synthetic.gbuffer;
    GBuffer::ColourPass& diffuse = g.colour_passes["DiffCol"];
    GBuffer::ColourPass& gloss = g.colour_passes["GlossCol"];
    for (GBuffer::ColourPass* pass : {&diffuse, &gloss}) {
      for (std::vector<float>* plane : {&pass->r, &pass->g, &pass->b})
        plane->assign(g.pixel_count(), 1);
    }
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
      const bool on_floor = g.position_y[i] == 0;
      const bool dark =
          (int(std::floor(g.position_x[i])) + int(std::floor(g.position_z[i]))) % 2 != 0;
      const Rgb colour = !on_floor ? Rgb{0.6f, 0.8f, 1.0f}
                         : dark    ? Rgb{0.9f, 0.35f, 0.2f}
                                   : Rgb{1, 1, 1};
      diffuse.r[i] = colour[0];
      diffuse.g[i] = colour[1];
      diffuse.b[i] = colour[2];
      if (on_floor) gloss.r[i] = gloss.g[i] = gloss.b[i] = 0.4f;
    }
  }
  return synthetic;
}

SceneAndGBuffer make_light_field(const LightFieldOptions& options) {
  SceneAndGBuffer field;
  const float side = std::sqrt(float(options.light_count) / options.density);
  Scene& scene = field.scene;
  scene.observer = {0, 2 * side, 0};
  scene.materials = {
      {"floor", {0.002f, 0.002f, 0.002f}, {0.6f, 0.55f, 0.5f}, {0.3f, 0.3f, 0.3f}, 16}};
  std::mt19937 rng(options.seed);
  scene.lights.reserve(std::size_t(options.light_count));
  for (int m = 0; m < options.light_count; ++m) {
    Light light;
    light.position = {(uniform(rng) - 0.5f) * side, 0.05f + 0.45f * uniform(rng),
                      (uniform(rng) - 0.5f) * side};
    light.intensity = {0.3f * (0.5f + uniform(rng)), 0.3f * (0.5f + uniform(rng)),
                       0.3f * (0.5f + uniform(rng))};
    light.range = 0.2f + 0.8f * uniform(rng);
    scene.lights.push_back(light);
  }
  // y = h(x, z) = 0.04 (sin 3x cos 2.5z + sin 1.3(x + z)), normal (-dh/dx, 1, -dh/dz).
  GBuffer& g = field.gbuffer;
  g = GBuffer(options.width, options.height);
  for (int y = 0; y < options.height; ++y) {
    for (int x = 0; x < options.width; ++x) {
      const float px = ((float(x) + 0.5f) / float(options.width) - 0.5f) * side;
      const float pz = ((float(y) + 0.5f) / float(options.height) - 0.5f) * side;
      const float h = 0.04f * (std::sin(3 * px) * std::cos(2.5f * pz) + std::sin(1.3f * (px + pz)));
      const float dx =
          0.04f * (3 * std::cos(3 * px) * std::cos(2.5f * pz) + 1.3f * std::cos(1.3f * (px + pz)));
      const float dz = 0.04f * (-2.5f * std::sin(3 * px) * std::sin(2.5f * pz) +
                                1.3f * std::cos(1.3f * (px + pz)));
      g.set_pixel(std::size_t(y) * std::size_t(options.width) + std::size_t(x), {px, h, pz},
                  {-dx, 1, -dz});
    }
  }
  return field;
}

SceneAndGBuffer make_light_demo(LightType type, int width, int height) {
  SyntheticOptions options;
  options.width = width;
  options.height = height;
  options.light_count = 0;
  options.floor_size = 10;
  options.shininess = 32;
  options.colour_passes = true;
  SceneAndGBuffer demo = make_synthetic(options);
  Scene& scene = demo.scene;
  scene.background = {0.02f, 0.02f, 0.03f};
  // The ambient part is ka times the sum of every light's intensity: kept dim.
  scene.materials[0].ambient = {0.003f, 0.003f, 0.003f};
  if (type == LightType::directional) {
    Light sun{{0, 0, 0}, {1.0f, 0.92f, 0.8f}};
    sun.type = LightType::directional;
    sun.direction = {-0.6f, -0.5f, -0.4f};
    scene.lights = {sun};
  } else if (type == LightType::spot) {
    const Rgb colours[3] = {{2.5f, 0.6f, 0.3f}, {0.3f, 1.2f, 2.5f}, {1.8f, 1.8f, 1.6f}};
    const Vec3 targets[3] = {{-2.5f, 0, 1}, {2.5f, 0, 1}, {0, 0, -2}};
    for (int k = 0; k < 3; ++k) {
      Light light{{targets[k][0] * 0.6f, 4, targets[k][2] + 1}, colours[k]};
      light.type = LightType::spot;
      light.direction = sub(targets[k], light.position);
      light.inner_cone_angle = 0.25f;
      light.outer_cone_angle = 0.38f;
      light.attenuation = {0.5f, 0, 0.03f};
      scene.lights.push_back(light);
    }
  } else {
    for (const Vec3& position : {Vec3{-1, 0.7f, 1}, Vec3{3, 0.9f, -1}}) {  // between spheres
      Light light{position, {1.2f, 1.05f, 0.85f}};
      light.attenuation = {0, 0, 1};  // the inverse-square law
      scene.lights.push_back(light);
    }
  }
  return demo;
}

}  // namespace phongcl
