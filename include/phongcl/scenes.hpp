#pragma once

#include <phongcl/export.hpp>

#include <cstdint>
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

// Spheres on a ground plane seen by a perspective camera, lit by `light_count` point
// lights placed pseudo-randomly from `seed` above the floor; one material.
struct SyntheticOptions {
  int width = 512;
  int height = 512;
  int light_count = 64;
  std::uint32_t seed = 1;
  float shininess = 24.5f;
  float floor_size = 20;  // the floor spans [-floor_size/2, floor_size/2]^2 at y = 0
  float light_range = 0;  // > 0: every light gets a range in [light_range/3, light_range]
};
PHONGCL_API SceneAndGBuffer make_synthetic(const SyntheticOptions& options);

}  // namespace phongcl
