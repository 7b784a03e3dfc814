#pragma once

#include <future>
#include <phongcl/context.hpp>
#include <phongcl/device_group.hpp>
#include <phongcl/export.hpp>
#include <phongcl/types.hpp>

namespace phongcl {

// The result of a shade that runs in the background.
class PHONGCL_API ShadeHandle {
 public:
  ShadeHandle() = default;
  explicit ShadeHandle(std::future<Image> result) : result_(std::move(result)) {}

  // False for a default-constructed handle and after wait().
  bool valid() const { return result_.valid(); }
  // True once the shade has finished (or failed), so that wait() returns at once.
  bool ready() const;
  // Blocks until the shade has finished; returns its image or throws its Error. Once only.
  Image wait();

 private:
  std::future<Image> result_;  // destroying an unfinished handle waits for the shade
};

// Start shading on a thread of their own and return at once. The handle owns the inputs
// (move them in to save a copy); the context or group must outlive the handle. Several
// shades may run at once on one Context: each gets its own command queue.
PHONGCL_API ShadeHandle shade_async(Context& context, GBuffer gbuffer, Scene scene,
                                    const ShadeOptions& options = {});
PHONGCL_API ShadeHandle shade_async(DeviceGroup& devices, GBuffer gbuffer, Scene scene,
                                    const ShadeOptions& options = {});

}  // namespace phongcl
