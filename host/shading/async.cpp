#include <chrono>
#include <phongcl/async.hpp>
#include <phongcl/error.hpp>

namespace phongcl {
namespace {

template <typename Shader>
ShadeHandle start_shade(Shader& shader, GBuffer gbuffer, Scene scene, const ShadeOptions& options) {
  return ShadeHandle(std::async(
      std::launch::async,
      [&shader, options](const GBuffer& owned_gbuffer, const Scene& owned_scene) {
        return shader.shade(owned_gbuffer, owned_scene, options);
      },
      std::move(gbuffer), std::move(scene)));
}

}  // namespace

bool ShadeHandle::ready() const {
  if (!result_.valid()) throw Error("ShadeHandle::ready: the handle holds no shade");
  return result_.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

Image ShadeHandle::wait() {
  if (!result_.valid()) throw Error("ShadeHandle::wait: the handle holds no shade");
  return result_.get();
}

ShadeHandle shade_async(Context& context, GBuffer gbuffer, Scene scene,
                        const ShadeOptions& options) {
  return start_shade(context, std::move(gbuffer), std::move(scene), options);
}

ShadeHandle shade_async(DeviceGroup& devices, GBuffer gbuffer, Scene scene,
                        const ShadeOptions& options) {
  return start_shade(devices, std::move(gbuffer), std::move(scene), options);
}

}  // namespace phongcl
