// The shading kernel's arguments by name, in the order of kernels/phong.cl's signature.
// The host binds each by its name here, never by counting; the test
// KernelArguments.MatchTheKernelsSignature builds the kernel with -cl-kernel-arg-info and
// checks every name and position against the kernel itself.
#pragma once

#include <array>

namespace phongcl {

enum KernelArgument : unsigned {
  kPositionX,
  kPositionY,
  kPositionZ,
  kNormalX,
  kNormalY,
  kNormalZ,
  kMaterialIndex,
  kAmbientPassR,
  kAmbientPassG,
  kAmbientPassB,
  kDiffusePassR,
  kDiffusePassG,
  kDiffusePassB,
  kSpecularPassR,
  kSpecularPassG,
  kSpecularPassB,
  kLights,
  kLightShapes,
  kTileLightOffsets,
  kTileLights,
  kRowVectors,
  kTilesX,
  kTileShift,
  kTileRowsShift,
  kMaterials,
  kAmbientIntensity,
  kIntensityExponent,
  kObserverX,
  kObserverY,
  kObserverZ,
  kBackgroundR,
  kBackgroundG,
  kBackgroundB,
  kOut,
  kPlaneStride,
  kKernelArgumentCount
};

// The names kernels/phong.cl gives them, by KernelArgument.
inline constexpr std::array<const char*, kKernelArgumentCount> kKernelArgumentNames = {
    "position_x",
    "position_y",
    "position_z",
    "normal_x",
    "normal_y",
    "normal_z",
    "material_index",
    "ambient_pass_r",
    "ambient_pass_g",
    "ambient_pass_b",
    "diffuse_pass_r",
    "diffuse_pass_g",
    "diffuse_pass_b",
    "specular_pass_r",
    "specular_pass_g",
    "specular_pass_b",
    "lights",
    "light_shapes",
    "tile_light_offsets",
    "tile_lights",
    "row_vectors",
    "tiles_x",
    "tile_shift",
    "tile_rows_shift",
    "materials",
    "ambient_intensity",
    "intensity_exponent",
    "observer_x",
    "observer_y",
    "observer_z",
    "background_r",
    "background_g",
    "background_b",
    "out",
    "plane_stride"};

}  // namespace phongcl
