#pragma once

#include <cstdint>
#include <phongcl/export.hpp>
#include <phongcl/types.hpp>

namespace phongcl {

struct SceneAndGBuffer {
  Scene scene;
  GBuffer gbuffer;
};

// The textbook figure of the Phong model, built procedurally (no input files): a top row
// of spheres shaded ambient only, diffuse only, specular only and all three; a bottom
// row with shininess 0, 1, 4, 16, 64 and 256, so the highlight visibly tightens.
PHONGCL_API SceneAndGBuffer make_demo(int width = 1200, int height = 560);

// Spheres on a ground plane seen by a perspective camera, lit by `light_count` lights
// placed pseudo-randomly from `seed` above the floor; one material.
struct SyntheticOptions {
  int width = 512;
  int height = 512;
  int light_count = 64;
  std::uint32_t seed = 1;
  float shininess = 24.5f;
  float floor_size = 20;  // the floor spans [-floor_size/2, floor_size/2]^2 at y = 0
  float light_range = 0;  // > 0: every light gets a range in [light_range/3, light_range]
  // Directional lights come from above at random angles; spot lights hang low over the
  // floor (like ranged lights), pointing down within 0.3 rad, with an outer cone angle
  // of spot_angle and an inner one of 0.7 times it.
  LightType light_type = LightType::point;
  float spot_angle = 0.6f;
  std::array<float, 3> attenuation{1, 0, 0};  // for point and spot lights
  // A checkered "DiffCol" and a flat "GlossCol" pass that the material names.
  bool colour_passes = false;
};
PHONGCL_API SceneAndGBuffer make_synthetic(const SyntheticOptions& options);

// A bumpy floor (a height field) seen straight from above, lit by `light_count` ranged
// point lights of equal density (`density` per unit area: the floor's side grows with
// the light count), hanging 0.05 to 0.5 over it with ranges 0.2 to 1: a pixel meets
// about as many lights whatever the count (a city at night, particle lights).
struct LightFieldOptions {
  int width = 2048;
  int height = 2048;
  int light_count = 4096;
  float density = 25;
  std::uint32_t seed = 1;
};
PHONGCL_API SceneAndGBuffer make_light_field(const LightFieldOptions& options);

// The light types on the synthetic floor (docs/model.md): `directional` a low sun,
// `spot` three coloured spot cones, `point` two point lights with inverse-square
// attenuation; the floor is checkered by a DiffCol colour pass.
PHONGCL_API SceneAndGBuffer make_light_demo(LightType type, int width = 800, int height = 500);

}  // namespace phongcl
