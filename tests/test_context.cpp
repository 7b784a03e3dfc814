// Devices, contexts, the program cache and error naming.
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>

#include "test_helpers.hpp"

namespace phongcl::testing {
namespace {

TEST(Devices, ListsAtLeastOneDeviceAndTheDefaultIsACpu) {
  const std::vector<DeviceInfo> devices = list_devices();
  ASSERT_FALSE(devices.empty());
  EXPECT_TRUE(shared_context().device().is_cpu);
  EXPECT_FALSE(shared_context().device().name.empty());
}

TEST(Devices, TheDefaultIsPoclsFirstCpuDeviceWhereThereIsOne) {
  const char* set = std::getenv("PHONGCL_DEVICE");
  const std::string saved = set != nullptr ? set : "";
  ::unsetenv("PHONGCL_DEVICE");
  const std::vector<DeviceInfo> devices = list_devices();
  const auto pocl_cpu = std::find_if(devices.begin(), devices.end(), [](const DeviceInfo& d) {
    return d.is_cpu && d.selector.rfind("pocl:", 0) == 0;
  });
  const DeviceInfo chosen = Context().device();
  if (set != nullptr) ::setenv("PHONGCL_DEVICE", saved.c_str(), 1);
  if (pocl_cpu != devices.end()) {
    EXPECT_EQ(chosen.index, pocl_cpu->index);
  }
  EXPECT_TRUE(chosen.is_cpu);
}

TEST(Devices, AMissingDeviceIndexIsAClearError) {
  try {
    Context context(1000);
    FAIL() << "expected phongcl::Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("device 1000 does not exist"), std::string::npos);
  }
}

TEST(Devices, PhongclDeviceMustBeAnIndexOrAPlatformsDevice) {
  ::setenv("PHONGCL_DEVICE", "first", 1);
  EXPECT_THROW(Context context, Error);
  ::setenv("PHONGCL_DEVICE", "0", 1);
  EXPECT_EQ(Context().device().index, 0);
  const DeviceInfo last = list_devices().back();
  ::setenv("PHONGCL_DEVICE", last.selector.c_str(), 1);
  EXPECT_EQ(Context().device().index, last.index);
  ::unsetenv("PHONGCL_DEVICE");
}

TEST(Devices, EachDevicesSelectorNamesIt) {
  for (const DeviceInfo& device : list_devices()) {
    EXPECT_EQ(device_index(device.selector), device.index) << device.selector;
    EXPECT_EQ(device_index(std::to_string(device.index)), device.index);
    // The platform's name, abbreviated and in capitals, names it too.
    const std::string platform_prefix = device.platform.substr(0, 3);
    std::string upper = platform_prefix;
    std::transform(upper.begin(), upper.end(), upper.begin(),
                   [](unsigned char c) { return char(std::toupper(c)); });
    const int on_platform = std::stoi(device.selector.substr(device.selector.find(':') + 1));
    const int found = device_index(upper + ":" + std::to_string(on_platform));
    EXPECT_EQ(list_devices()[std::size_t(found)].platform.substr(0, 3), platform_prefix);
  }
  EXPECT_EQ(Context(list_devices().front().selector).device().index, 0);
}

TEST(Devices, ABadDeviceNameIsAClearError) {
  for (const char* bad : {"", "-1", "0x1", "1e3", "pocl:", ":0", "pocl:-1", "pocl:x"}) {
    EXPECT_THROW(device_index(bad), Error) << bad;
  }
  try {
    device_index("nosuchplatform:0");
    FAIL() << "expected phongcl::Error";
  } catch (const Error& error) {
    EXPECT_NE(
        std::string(error.what()).find("no OpenCL platform's name starts with 'nosuchplatform'"),
        std::string::npos);
  }
  const std::string selector = list_devices().front().selector;
  const std::string platform = selector.substr(0, selector.find(':'));
  EXPECT_THROW(device_index(platform + ":1000"), Error);
}

TEST(ProgramCache, ASecondShadeAndASecondContextBuildNothing) {
  const GBuffer pixel = one_pixel({0, 0, 0}, {0, 0, 1});
  Scene scene;
  scene.observer = {0, 0, 5};
  scene.materials = {material({0.1f, 0.1f, 0.1f}, {0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}, 8)};
  scene.lights = {{{0, 0, 3}, {1, 1, 1}, 0}};
  shared_context().shade(pixel, scene, Mode::precise);
  const std::size_t builds = detail::program_build_count();
  shared_context().shade(pixel, scene, Mode::precise);
  Context second;
  second.shade(pixel, scene, Mode::precise);
  EXPECT_EQ(detail::program_build_count(), builds);
  // Clearing the cache makes the next shade build again.
  clear_program_cache();
  second.shade(pixel, scene, Mode::precise);
  EXPECT_EQ(detail::program_build_count(), builds + 1);
}

TEST(Errors, OpenclCodesAreNamed) {
  EXPECT_EQ(opencl_error_name(-5), "CL_OUT_OF_RESOURCES");
  EXPECT_EQ(opencl_error_name(-11), "CL_BUILD_PROGRAM_FAILURE");
  EXPECT_EQ(opencl_error_name(-54), "CL_INVALID_WORK_GROUP_SIZE");
  EXPECT_EQ(opencl_error_name(-12345), "CL_UNKNOWN_ERROR(-12345)");
  const Error error("x", -5, "log");
  EXPECT_EQ(error.code(), -5);
  EXPECT_EQ(error.build_log(), "log");
}

TEST(Errors, ModesParseByName) {
  EXPECT_EQ(parse_mode("reference"), Mode::reference);
  EXPECT_EQ(parse_mode("precise"), Mode::precise);
  EXPECT_EQ(parse_mode("fast"), Mode::fast);
  EXPECT_THROW(parse_mode("turbo"), Error);
}

TEST(Demo, TheAmbientOnlySphereIsFlatAndTheRowsTightenTheirHighlights) {
  const SceneAndGBuffer demo = make_demo(600, 280);
  const Image image = shared_context().shade(demo.gbuffer, demo.scene);
  // Every lit pixel of material 0 (ambient only) has the same colour: ka * sum I.
  std::size_t ambient_pixels = 0;
  for (std::size_t i = 0; i < image.pixel_count(); ++i) {
    if (demo.gbuffer.material.empty() || demo.gbuffer.material[i] != 0) continue;
    if (!std::isfinite(demo.gbuffer.position_x[i])) continue;
    ++ambient_pixels;
    EXPECT_FLOAT_EQ(image.plane(0)[i], demo.scene.materials[0].ambient[0]);
  }
  EXPECT_GT(ambient_pixels, 1000u);
  // Higher shininess: fewer pixels where specular exceeds a tenth of its peak.
  ShadeOptions options;
  options.aov = true;
  const Image parts = shared_context().shade(demo.gbuffer, demo.scene, options);
  const std::size_t specular_r = parts.channel_index("specular.R");
  std::size_t previous = image.pixel_count();
  for (int32_t m = 5; m <= 9; ++m) {  // shininess 1, 4, 16, 64, 256
    std::size_t bright = 0;
    for (std::size_t i = 0; i < parts.pixel_count(); ++i) {
      if (!demo.gbuffer.material.empty() && demo.gbuffer.material[i] == m &&
          parts.plane(specular_r)[i] > 0.1f * demo.scene.materials[std::size_t(m)].specular[0]) {
        ++bright;
      }
    }
    EXPECT_LT(bright, previous) << "material " << m;
    EXPECT_GT(bright, 0u) << "material " << m;
    previous = bright;
  }
}

TEST(ZeroCopy, GivesTheSameBitsAsCopiedBuffers) {
  // 320 is a whole number of vectors in every mode, so the CPU device shades in place.
  const SceneAndGBuffer demo = make_demo(320, 96);
  for (Mode mode : {Mode::reference, Mode::precise, Mode::fast}) {
    ShadeOptions options;
    options.mode = mode;
    options.aov = true;
    options.light_count_aov = true;
    const Image in_place = shared_context().shade(demo.gbuffer, demo.scene, options);
    options.zero_copy = false;
    const Image copied = shared_context().shade(demo.gbuffer, demo.scene, options);
    ASSERT_EQ(in_place.channels, copied.channels);
    ASSERT_EQ(in_place.planes.size(), copied.planes.size());
    EXPECT_EQ(std::memcmp(in_place.planes.data(), copied.planes.data(),
                          in_place.planes.size() * sizeof(float)),
              0)
        << to_string(mode);
    // And the result is a real image: the demo's lit pixels are not all black.
    EXPECT_GT(*std::max_element(in_place.planes.begin(), in_place.planes.end()), 0.1f);
  }
}

TEST(ContextTiming, TimeKernelTakesAModeAndTimesEachRun) {
  SyntheticOptions options;
  options.width = options.height = 64;
  options.light_count = 4;
  const SceneAndGBuffer input = make_synthetic(options);
  const std::vector<double> seconds =
      detail::time_kernel(shared_context(), input.gbuffer, input.scene, Mode::fast, 3);
  ASSERT_EQ(seconds.size(), 3u);
  for (double s : seconds) EXPECT_GT(s, 0);
}

}  // namespace
}  // namespace phongcl::testing
