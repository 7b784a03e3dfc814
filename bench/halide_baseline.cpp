#include "halide_baseline.hpp"

#include <HalideBuffer.h>

#include <phongcl/error.hpp>
#include <vector>

#include "baselines.hpp"

// kHalideSchedules: every schedule's four pipelines (bench/halide_phong_generator.cpp).
#include "halide_schedules.h"

namespace phongcl::bench {

std::vector<std::string> halide_schedules() {
  std::vector<std::string> names;
  for (const HalideSchedule& schedule : kHalideSchedules) names.push_back(schedule.name);
  return names;
}

HalideShader::HalideShader(bool fast, int schedule) : fast_(fast), schedule_(schedule) {
  if (schedule < 0 || std::size_t(schedule) >= std::size(kHalideSchedules)) {
    throw Error("Halide baseline: no schedule " + std::to_string(schedule));
  }
}

std::string HalideShader::schedule_name() const { return kHalideSchedules[schedule_].name; }

Image HalideShader::shade(const GBuffer& gbuffer, const Scene& scene) {
  Image image;
  shade(gbuffer, scene, image);
  return image;
}

void HalideShader::shade(const GBuffer& gbuffer, const Scene& scene, Image& image) {
  using Halide::Runtime::Buffer;
  std::vector<float> lights;
  double ambient[3] = {0, 0, 0};
  for (const Light& light : scene.lights) {
    if (light.range > 0) throw Error("Halide baseline: lights with a range are not supported");
    lights.insert(lights.end(), {light.position[0], light.position[1], light.position[2],
                                 light.intensity[0], light.intensity[1], light.intensity[2]});
    for (int c = 0; c < 3; ++c) ambient[c] += light.intensity[c];
  }
  std::vector<float> materials;
  for (const Material& m : scene.materials) {
    if (!(m.shininess > 0)) throw Error("Halide baseline: shininess must be > 0");
    materials.insert(materials.end(),
                     {m.ambient[0], m.ambient[1], m.ambient[2], m.diffuse[0], m.diffuse[1],
                      m.diffuse[2], m.specular[0], m.specular[1], m.specular[2], m.shininess});
  }
  const int w = gbuffer.width, h = gbuffer.height;
  auto plane = [w, h](const std::vector<float>& values) {
    return Buffer<float>(const_cast<float*>(values.data()), w, h);
  };
  Buffer<float> px = plane(gbuffer.position_x), py = plane(gbuffer.position_y),
                pz = plane(gbuffer.position_z), nx = plane(gbuffer.normal_x),
                ny = plane(gbuffer.normal_y), nz = plane(gbuffer.normal_z);
  Buffer<float> light_buffer(lights.data(), 6, int(scene.lights.size()));
  Buffer<float> material_buffer(materials.data(), 10, int(scene.materials.size()));
  if (image.width != w || image.height != h || image.channels.size() != 3) {
    image = make_rgb_image(w, h);
  }
  Buffer<float> out(image.planes.data(), w, h, 3);
  const float ar = float(ambient[0]), ag = float(ambient[1]), ab = float(ambient[2]);
  const Vec3& o = scene.observer;
  const Rgb& b = scene.background;

  // A G-buffer without a material plane is material 0 everywhere.
  int status;
  const HalideSchedule& pipelines = kHalideSchedules[schedule_];
  if (scene.materials.size() > 1 && !gbuffer.material.empty()) {
    Buffer<int32_t> index(const_cast<int32_t*>(gbuffer.material.data()), w, h);
    status = (fast_ ? pipelines.fast_pow_materials : pipelines.pow_materials)(
        px, py, pz, nx, ny, nz, index, light_buffer, material_buffer, o[0], o[1], o[2], b[0], b[1],
        b[2], ar, ag, ab, out);
  } else {
    status = (fast_ ? pipelines.fast_pow : pipelines.pow)(px, py, pz, nx, ny, nz, light_buffer,
                                                          material_buffer, o[0], o[1], o[2], b[0],
                                                          b[1], b[2], ar, ag, ab, out);
  }
  if (status != 0) {
    throw Error("Halide baseline: the pipeline failed with " + std::to_string(status));
  }
}

}  // namespace phongcl::bench
