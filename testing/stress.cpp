#include <cmath>
#include <cstdio>
#include <limits>
#include <phongcl/testing/stress.hpp>
#include <random>

namespace phongcl {
namespace {

// Uniform in [low, high) from a generator specified exactly by the standard.
float uniform(std::mt19937& rng, float low, float high) {
  return low + (high - low) * (float(rng() >> 8) * 0x1p-24f);
}

std::string exponent_name(const char* what, double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%s %g", what, value);
  return text;
}

// 32 x 16 pixels on a bumpy sheet facing the observer, four materials with every
// coefficient non-zero, 32 lights in front (a quarter of them ranged).
StressCase base_case(std::uint32_t seed) {
  std::mt19937 rng(seed);
  StressCase base;
  base.gbuffer = GBuffer(32, 16);
  for (std::size_t i = 0; i < base.gbuffer.pixel_count(); ++i) {
    const float nx = uniform(rng, -0.6f, 0.6f), ny = uniform(rng, -0.6f, 0.6f);
    base.gbuffer.set_pixel(i, {uniform(rng, -2, 2), uniform(rng, -2, 2), uniform(rng, -0.5f, 0.5f)},
                           {nx, ny, 1}, int32_t(i % 4));
  }
  Scene& scene = base.scene;
  scene.observer = {0.3f, -0.2f, 6};
  scene.background = {0.1f, 0.2f, 0.3f};
  const float shininess[] = {1, 8, 24.5f, 100};
  for (float alpha : shininess) {
    scene.materials.push_back(
        {"m",
         {uniform(rng, 0.05f, 0.3f), uniform(rng, 0.05f, 0.3f), uniform(rng, 0.05f, 0.3f)},
         {uniform(rng, 0.1f, 0.6f), uniform(rng, 0.1f, 0.6f), uniform(rng, 0.1f, 0.6f)},
         {uniform(rng, 0.1f, 0.6f), uniform(rng, 0.1f, 0.6f), uniform(rng, 0.1f, 0.6f)},
         alpha});
  }
  for (int m = 0; m < 32; ++m) {
    scene.lights.push_back({{uniform(rng, -4, 4), uniform(rng, -4, 4), uniform(rng, 0.5f, 5)},
                            {uniform(rng, 0, 0.1f), uniform(rng, 0, 0.1f), uniform(rng, 0, 0.1f)},
                            m % 4 == 0 ? uniform(rng, 2, 6) : 0.0f});
  }
  return base;
}

// base_case's first 256 pixels as 16 x 16, for the cases with 65,536 lights.
StressCase small_case(std::uint32_t seed) {
  StressCase c = base_case(seed);
  const GBuffer source = c.gbuffer;
  c.gbuffer = GBuffer(16, 16);
  for (std::size_t i = 0; i < c.gbuffer.pixel_count(); ++i) {
    c.gbuffer.set_pixel(i, {source.position_x[i], source.position_y[i], source.position_z[i]},
                        {source.normal_x[i], source.normal_y[i], source.normal_z[i]},
                        int32_t(i % 4));
  }
  return c;
}

void scale_geometry(StressCase& c, float factor, Vec3 offset = {0, 0, 0}) {
  auto move = [&](float& value, int axis) { value = value * factor + offset[axis]; };
  for (std::size_t i = 0; i < c.gbuffer.pixel_count(); ++i) {
    move(c.gbuffer.position_x[i], 0);
    move(c.gbuffer.position_y[i], 1);
    move(c.gbuffer.position_z[i], 2);
  }
  for (Light& light : c.scene.lights) {
    for (int axis = 0; axis < 3; ++axis) move(light.position[axis], axis);
    light.range *= factor;
  }
  for (int axis = 0; axis < 3; ++axis) move(c.scene.observer[axis], axis);
}

// A flat sheet z = 0 with normal +z, and lights far away just above its plane, so that
// cos(theta_n) is about `cosine` at every pixel (or exactly 0 when cosine is 0).
StressCase grazing_case(double cosine) {
  StressCase c = base_case(7);
  for (std::size_t i = 0; i < c.gbuffer.pixel_count(); ++i) {
    c.gbuffer.position_z[i] = 0;
    c.gbuffer.normal_x[i] = c.gbuffer.normal_y[i] = 0;
    c.gbuffer.normal_z[i] = 1;
  }
  c.scene.lights.clear();
  const float distance = 100;
  for (int m = 0; m < 8; ++m) {
    const float angle = float(m) * 0.785398f;
    c.scene.lights.push_back(
        {{distance * std::cos(angle), distance * std::sin(angle), float(distance * cosine)},
         {0.3f, 0.2f, 0.1f},
         0});
  }
  c.scene.observer = {-50, 20, 0.5f};
  return c;
}

// grazing_case on a sheet tilted so that its normal (0.3, -0.4, 0.866) is no axis: the
// pixels lie in the sheet's plane through the origin, the lights 100 away at elevation
// asin(cosine) over it.
StressCase tilted_grazing_case(double cosine) {
  StressCase c = base_case(12);
  const double n[3] = {0.3, -0.4, 0.866};
  const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const double unit[3] = {n[0] / length, n[1] / length, n[2] / length};
  // Two tangents: a = unit x (0, 0, 1) normalized, b = unit x a.
  double a[3] = {unit[1], -unit[0], 0};
  const double a_length = std::hypot(a[0], a[1]);
  for (double& value : a) value /= a_length;
  const double b[3] = {unit[1] * a[2] - unit[2] * a[1], unit[2] * a[0] - unit[0] * a[2],
                       unit[0] * a[1] - unit[1] * a[0]};
  std::mt19937 rng(12);
  for (std::size_t i = 0; i < c.gbuffer.pixel_count(); ++i) {
    const double u = uniform(rng, -2, 2), w = uniform(rng, -2, 2);
    c.gbuffer.set_pixel(
        i, {float(u * a[0] + w * b[0]), float(u * a[1] + w * b[1]), float(u * a[2] + w * b[2])},
        {float(n[0]), float(n[1]), float(n[2])}, int32_t(i % 4));
  }
  c.scene.lights.clear();
  const double distance = 100, along = distance * std::sqrt(1 - cosine * cosine);
  for (int m = 0; m < 8; ++m) {
    const double angle = m * 0.785398;
    Vec3 position;
    for (int axis = 0; axis < 3; ++axis) {
      position[axis] = float(along * (std::cos(angle) * a[axis] + std::sin(angle) * b[axis]) +
                             distance * cosine * unit[axis]);
    }
    c.scene.lights.push_back({position, {0.3f, 0.2f, 0.1f}, 0});
  }
  for (int axis = 0; axis < 3; ++axis) {
    c.scene.observer[axis] = float(-50 * a[axis] + 20 * b[axis] + 0.5 * unit[axis]);
  }
  return c;
}

// Two spot lights at height 3 over the sheet z = 0 (normal +z), their axes tilted from
// straight down so that every component of l and of the axis carries rounding. Pixels
// where the rays at chosen angles from the axis meet the sheet: a quarter on the outer
// cone's edge itself (`on_edge`), half where the cone's t is log-uniform in [1e-4, 1]
// (where a small error of t is a large one of s = t^2), the rest at angles uniform in
// [0, 2 outer]. Materials with every coefficient, or only diffuse (`diffuse_only`: the
// cone factor is then the whole pixel).
StressCase spot_case(float inner, float outer, bool on_edge, bool diffuse_only) {
  StressCase c = base_case(13);
  c.scene.lights.clear();
  const Vec3 light_positions[2] = {{0, 0, 3}, {0.5f, -0.25f, 3}};
  const Vec3 axes[2] = {{0.3f, -0.2f, -1}, {-0.15f, 0.35f, -1}};
  for (int k = 0; k < 2; ++k) {
    Light light{light_positions[k], {0.3f, 0.2f, 0.1f}, 0};
    light.type = LightType::spot;
    light.direction = axes[k];
    light.inner_cone_angle = inner;
    light.outer_cone_angle = outer;
    c.scene.lights.push_back(light);
  }
  const double cos_outer = std::cos(double(outer)), cos_inner = std::cos(double(inner));
  const double width = std::max(1e-3, cos_inner - cos_outer);
  std::mt19937 rng(13);
  for (std::size_t i = 0; i < c.gbuffer.pixel_count(); ++i) {
    const int k = int(i % 2);
    double angle;
    if (on_edge && i % 4 < 2) {
      angle = outer;
    } else if (i % 4 < 3 || !on_edge) {
      const double t = std::pow(10.0, -4.0 * uniform(rng, 0, 1));
      angle = std::acos(std::min(1.0, cos_outer + t * width));
    } else {
      angle = uniform(rng, 0, 2) * double(outer);
    }
    // The ray at `angle` from the axis, turned about it by a random angle.
    double a[3] = {axes[k][0], axes[k][1], axes[k][2]};
    const double a_length = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    for (double& value : a) value /= a_length;
    double u[3] = {a[1], -a[0], 0};  // a x (0, 0, 1), unit
    const double u_length = std::hypot(u[0], u[1]);
    for (double& value : u) value /= u_length;
    const double w[3] = {a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2],
                         a[0] * u[1] - a[1] * u[0]};
    const double turn = uniform(rng, 0, 6.2831853f);
    double ray[3];
    for (int axis = 0; axis < 3; ++axis) {
      ray[axis] = std::cos(angle) * a[axis] +
                  std::sin(angle) * (std::cos(turn) * u[axis] + std::sin(turn) * w[axis]);
    }
    const double along = -double(light_positions[k][2]) / ray[2];  // to z = 0
    c.gbuffer.set_pixel(i,
                        {float(light_positions[k][0] + along * ray[0]),
                         float(light_positions[k][1] + along * ray[1]), 0},
                        {0, 0, 1}, int32_t(i % 4));
  }
  if (diffuse_only) {
    for (Material& m : c.scene.materials) m.ambient = m.specular = {0, 0, 0};
  }
  return c;
}

// A colour pass `name` of `value` on every other pixel, 1 on the others.
void add_pass(StressCase& c, const std::string& name, float value) {
  GBuffer::ColourPass& planes = c.gbuffer.colour_passes[name];
  for (std::vector<float>* plane : {&planes.r, &planes.g, &planes.b}) {
    plane->assign(c.gbuffer.pixel_count(), 1.0f);
    for (std::size_t i = 0; i < plane->size(); i += 2) (*plane)[i] = value;
  }
}

}  // namespace

bool StressResult::passed() const {
  return error.non_finite == 0 && (!bounded || error.max_relative <= mode_error_bound(mode));
}

std::vector<StressCase> stress_cases() {
  std::vector<StressCase> cases;
  auto add = [&](StressCase c, std::string family, std::string name) {
    c.family = std::move(family);
    c.name = std::move(name);
    cases.push_back(std::move(c));
  };

  add(base_case(1), "baseline", "pleasant scene");
  for (float factor : {1e-20f, 1e-12f, 1e12f, 1e20f, 1e25f}) {
    StressCase c = base_case(2);
    scale_geometry(c, factor);
    add(std::move(c), "scale", exponent_name("geometry x", factor));
  }
  for (float length : {1e-30f, 1e-20f, 1e-10f, 1e10f, 1e20f, 1e30f}) {
    StressCase c = base_case(3);
    for (std::size_t i = 0; i < c.gbuffer.pixel_count(); ++i) {
      c.gbuffer.normal_x[i] *= length;
      c.gbuffer.normal_y[i] *= length;
      c.gbuffer.normal_z[i] *= length;
    }
    add(std::move(c), "normal length", exponent_name("normals x", length));
  }
  {
    StressCase c = base_case(4);
    for (std::size_t m = 0; m < c.scene.lights.size(); m += 2) {
      const std::size_t i = (m * 37) % c.gbuffer.pixel_count();
      c.scene.lights[m].position = {c.gbuffer.position_x[i], c.gbuffer.position_y[i],
                                    c.gbuffer.position_z[i]};
    }
    add(std::move(c), "on surface", "lights exactly on surface points");
    StressCase o = base_case(4);
    o.scene.observer = {o.gbuffer.position_x[5], o.gbuffer.position_y[5], o.gbuffer.position_z[5]};
    add(std::move(o), "on surface", "observer exactly on a surface point");
  }
  // One shininess for every material: 1.5, 24.5 and 32 raise the lobe by a multiplication
  // chain in both modes, 1000 in fast only (-DSHININESS_HALVES), the others by log and exp.
  for (float alpha : {0.0f, 1e-6f, 0.5f, 1.5f, 24.5f, 32.0f, 1000.0f, 10000.0f}) {
    StressCase c = base_case(5);
    for (Material& m : c.scene.materials) m.shininess = alpha;
    c.bounded = alpha <= 1000;
    add(std::move(c), "shininess", exponent_name("shininess", alpha));
  }
  {
    // One term alone: no ambient part dilutes the error of a small diffuse or specular value.
    StressCase diffuse = base_case(11), specular = base_case(11);
    for (Material& m : diffuse.scene.materials) m.ambient = m.specular = {0, 0, 0};
    for (Material& m : specular.scene.materials) m.ambient = m.diffuse = {0, 0, 0};
    StressCase sharp = specular, chained = specular;
    for (Material& m : sharp.scene.materials) m.shininess = 1000;
    for (Material& m : chained.scene.materials) m.shininess = 24.5f;
    // With a specular pass each pixel computes its own lobe limits and rescue bound (the
    // kernel's path without MATERIAL_LOBE_LIMITS), here where the rescue is needed.
    StressCase passed = sharp;
    add_pass(passed, "GlossCol", 0.5f);
    for (Material& m : passed.scene.materials) m.specular_pass = "GlossCol";
    add(std::move(diffuse), "single term", "diffuse only (ka = ks = 0)");
    add(std::move(specular), "single term", "specular only (ka = kd = 0)");
    add(std::move(sharp), "single term", "specular only, shininess 1000");
    add(std::move(chained), "single term", "specular only, shininess 24.5 (a chain)");
    add(std::move(passed), "single term", "specular only, shininess 1000, through a GlossCol pass");
  }
  for (double cosine : {1e-7, 1e-5, 1e-3}) {
    add(grazing_case(cosine), "grazing", exponent_name("cos(theta_n) about", cosine));
  }
  add(grazing_case(0), "grazing", "lights in the tangent plane");
  for (double cosine : {1e-7, 1e-5, 1e-3, 3e-2}) {
    // Diffuse alone on a sheet whose normal is no axis (so the dot product of rounded unit
    // vectors has rounding in every term): the grazing cosine is the whole pixel.
    StressCase c = tilted_grazing_case(cosine);
    for (Material& m : c.scene.materials) m.ambient = m.specular = {0, 0, 0};
    add(std::move(c), "grazing", exponent_name("diffuse only, tilted, cos(theta_n) about", cosine));
  }
  {
    StressCase c = small_case(6);
    std::mt19937 rng(6);
    c.scene.lights.clear();
    for (int m = 0; m < 65536; ++m) {
      const float power = 3.0f / 65536;
      c.scene.lights.push_back(
          {{uniform(rng, -4, 4), uniform(rng, -4, 4), uniform(rng, 0.5f, 5)},
           {power * uniform(rng, 0, 1), power * uniform(rng, 0, 1), power * uniform(rng, 0, 1)},
           0});
    }
    add(std::move(c), "many lights", "65,536 lights of small intensity");
  }
  {
    const float huge = std::numeric_limits<float>::max();
    StressCase one = base_case(8);
    one.scene.lights.resize(1);
    one.scene.lights[0].range = 0;
    one.scene.lights[0].intensity = {huge, huge / 2, huge / 4};
    for (Material& m : one.scene.materials) {  // ka + kd + ks <= 1: the true value is finite
      m.ambient = {0.1f, 0.1f, 0.1f};
      m.diffuse = {0.4f, 0.4f, 0.4f};
      m.specular = {0.4f, 0.4f, 0.4f};
    }
    StressCase four = one;
    four.scene.lights = base_case(8).scene.lights;
    four.scene.lights.resize(4);
    for (Light& light : four.scene.lights) light.intensity = {huge / 4, huge / 4, huge / 4};
    // The same through a specular pass: each pixel computes its own lobe floor's limit.
    StressCase passed = one;
    add_pass(passed, "GlossCol", 0.5f);
    for (Material& m : passed.scene.materials) m.specular_pass = "GlossCol";
    add(std::move(one), "intensity", "one light near the float maximum");
    add(std::move(passed), "intensity",
        "one light near the float maximum, through a GlossCol pass");
    add(std::move(four), "intensity", "four lights summing to the float maximum");
    StressCase tiny = base_case(8);
    for (Light& light : tiny.scene.lights) {
      for (float& channel : light.intensity) channel *= 1e-36f;
    }
    add(std::move(tiny), "intensity", "intensities near the float minimum");
    StressCase dark = base_case(8);
    for (Material& m : dark.scene.materials) m.ambient = m.diffuse = m.specular = {0, 0, 0};
    add(std::move(dark), "zero", "all coefficients zero");
    StressCase unlit = base_case(8);
    for (Light& light : unlit.scene.lights) light.intensity = {0, 0, 0};
    add(std::move(unlit), "zero", "all intensities zero");
  }
  {
    StressCase c = base_case(9);
    scale_geometry(c, 1, {1e6f, -1e6f, 1e6f});
    add(std::move(c), "offset", "whole scene offset by 1e6");
  }
  {
    StressCase c = base_case(10);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < c.gbuffer.pixel_count(); i += 3) {
      switch ((i / 3) % 6) {
        case 0:
          c.gbuffer.position_x[i] = nan;
          break;
        case 1:
          c.gbuffer.position_z[i] = -inf;
          break;
        case 2:
          c.gbuffer.normal_y[i] = nan;
          break;
        case 3:
          c.gbuffer.normal_x[i] = inf;
          break;
        case 4:
          c.gbuffer.normal_x[i] = c.gbuffer.normal_y[i] = c.gbuffer.normal_z[i] = 0;
          break;
        case 5:
          c.gbuffer.material[i] = -1;
          break;
      }
    }
    add(std::move(c), "background", "NaN, Inf, zero normals, negative materials");
  }

  // Light types, attenuation and colour passes (docs/model.md).
  add(spot_case(0.2f, 0.5f, true, false), "spot", "cone edge exactly on pixels");
  add(spot_case(0.2f, 0.5f, true, true), "spot", "cone edge on pixels, diffuse only");
  add(spot_case(std::nextafter(0.5f - 1e-7f, 1.0f), 0.5f, false, true), "spot",
      "inner == outer - 1e-7, diffuse only");
  add(spot_case(0, 1e-4f, false, true), "spot", "cone of 1e-4 rad, diffuse only");
  {
    // Spots whose axes lie parallel to the sheet: the cone meets it at grazing angles.
    StressCase c = spot_case(0.3f, 1.2f, false, false);
    for (Light& light : c.scene.lights) {
      light.position[2] = 0.5f;
      light.direction = {1, 0.25f, 0};
    }
    add(std::move(c), "spot", "axes parallel to the surface");
  }
  {
    StressCase c = small_case(14);
    std::mt19937 rng(14);
    c.scene.lights.clear();
    for (int m = 0; m < 65536; ++m) {
      const float power = 3.0f / 65536;
      Light light{
          {uniform(rng, -4, 4), uniform(rng, -4, 4), uniform(rng, 0.5f, 5)},
          {power * uniform(rng, 0, 1), power * uniform(rng, 0, 1), power * uniform(rng, 0, 1)}};
      light.type = LightType::spot;
      light.direction = {uniform(rng, -1, 1), uniform(rng, -1, 1), -1};
      light.outer_cone_angle = uniform(rng, 0.1f, 1.5f);
      light.inner_cone_angle = light.outer_cone_angle * uniform(rng, 0, 0.9f);
      c.scene.lights.push_back(light);
    }
    add(std::move(c), "spot", "65,536 spot lights");
  }
  for (double cosine : {0.0, 1e-6}) {
    // Directional lights at elevation asin(cosine) over a sheet: 0 is exactly in the
    // tangent plane.
    StressCase c = grazing_case(0);
    c.scene.lights.clear();
    for (int m = 0; m < 4; ++m) {
      const double angle = m * 1.5707963;
      Light light{{0, 0, 0}, {0.3f, 0.2f, 0.1f}};
      light.type = LightType::directional;
      light.direction = {float(-std::cos(angle)), float(-std::sin(angle)), float(-cosine)};
      c.scene.lights.push_back(light);
    }
    c.scene.lights.push_back(c.scene.lights.front());
    c.scene.lights.back().direction = {0.1f, 0.2f, -1};  // and one from above
    add(std::move(c), "directional",
        cosine == 0 ? "exactly in the tangent plane" : "1e-6 above the tangent plane");
  }
  for (const std::array<float, 3>& attenuation :
       {std::array<float, 3>{0, 0, 1e30f}, std::array<float, 3>{1e-30f, 0, 0},
        std::array<float, 3>{0, 1e-30f, 0}}) {
    StressCase c = base_case(15);
    for (Light& light : c.scene.lights) light.attenuation = attenuation;
    c.scene.lights.front().attenuation = {1, 0, 0};  // one unattenuated light
    char name[64];
    std::snprintf(name, sizeof name, "attenuation [%g, %g, %g]", double(attenuation[0]),
                  double(attenuation[1]), double(attenuation[2]));
    add(std::move(c), "attenuation", name);
  }
  for (float value : {0.0f, 1e-30f, 1e30f}) {
    // Every coefficient times a pass of `value` on half the pixels (1 on the others).
    StressCase c = base_case(16);
    for (const char* pass : {"Emit", "DiffCol", "GlossCol"}) add_pass(c, pass, value);
    for (Material& m : c.scene.materials) {
      m.ambient_pass = "Emit";
      m.diffuse_pass = "DiffCol";
      m.specular_pass = "GlossCol";
    }
    add(std::move(c), "colour pass", exponent_name("pass values", double(value)));
  }
  return cases;
}

std::vector<StressResult> run_stress(Context& context, const std::vector<Mode>& modes) {
  std::vector<StressResult> results;
  for (const StressCase& c : stress_cases()) {
    const Image truth = context.shade(c.gbuffer, c.scene, Mode::reference);
    for (Mode mode : modes) {
      StressResult result;
      result.family = c.family;
      result.name = c.name;
      result.mode = mode;
      result.bounded = c.bounded;
      result.error = compare_images(context.shade(c.gbuffer, c.scene, mode), truth);
      results.push_back(result);
    }
  }
  return results;
}

}  // namespace phongcl
