// Small helpers shared by the tests: a one-pixel G-buffer, one shared Context, and the
// per-mode error bounds of docs/model.md, accuracy.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <phongcl/detail/measure.hpp>
#include <phongcl/phongcl.hpp>
#include <phongcl/testing/stress.hpp>

namespace phongcl::testing {

// One Context for the whole test binary: programs are built once per mode.
inline Context& shared_context() {
  static Context context;
  return context;
}

// The statistics of a shade with `options` and collect_stats (its image dropped); `shader`
// is a Context or a DeviceGroup.
template <class Shader>
ShadeStats shade_stats(Shader& shader, const GBuffer& gbuffer, const Scene& scene,
                       ShadeOptions options) {
  options.collect_stats = true;
  Image image;
  return shader.shade(gbuffer, scene, options, image);
}

inline const Mode kAllModes[] = {Mode::reference, Mode::precise, Mode::fast};

// The bounds of docs/model.md (mode_error_bound), and for the reference its one
// rounding to float.
inline double relative_bound(Mode mode) {
  return mode == Mode::reference ? 2e-7 : mode_error_bound(mode);
}

// A floor facing +z at z = 0, pixels 0.1 apart from the origin, material 0 everywhere.
inline GBuffer floor_facing_up(int width, int height) {
  GBuffer floor(width, height);
  for (std::size_t i = 0; i < floor.pixel_count(); ++i) {
    const std::size_t x = i % std::size_t(width), y = i / std::size_t(width);
    floor.set_pixel(i, {float(x) * 0.1f, float(y) * 0.1f, 0}, {0, 0, 1});
  }
  return floor;
}

inline GBuffer one_pixel(Vec3 position, Vec3 normal, int32_t material = 0) {
  GBuffer gbuffer(1, 1);
  gbuffer.set_pixel(0, position, normal, material);
  return gbuffer;
}

inline Material material(Rgb ka, Rgb kd, Rgb ks, float shininess) {
  return Material{"test", ka, kd, ks, shininess};
}

// Shades one pixel and returns its R, G, B.
inline Rgb shade_one(const GBuffer& gbuffer, const Scene& scene, Mode mode) {
  Image image = shared_context().shade(gbuffer, scene, mode);
  return {image.plane(0)[0], image.plane(1)[0], image.plane(2)[0]};
}

// Expects every channel within the mode's relative bound of the expected value.
inline void expect_rgb_near(const Rgb& actual, const std::array<double, 3>& expected, Mode mode) {
  for (int c = 0; c < 3; ++c) {
    const double tolerance = relative_bound(mode) * std::max(std::fabs(expected[c]), 1e-6);
    EXPECT_NEAR(actual[c], expected[c], tolerance)
        << "channel " << c << " in mode " << to_string(mode);
  }
}

}  // namespace phongcl::testing

namespace phongcl::testing {
// Names parameterized tests after the mode: ClosedForm/AllModes.X/precise.
inline std::string mode_test_name(const ::testing::TestParamInfo<Mode>& param_info) {
  return to_string(param_info.param);
}
}  // namespace phongcl::testing

#include <unistd.h>

#include <filesystem>

namespace phongcl::testing {
// An empty directory of this process's own under the system's temporary directory, so
// that test runs side by side (ctest -j, two build trees) never share files.
inline std::filesystem::path fresh_temp_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("phongcl_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}
}  // namespace phongcl::testing
