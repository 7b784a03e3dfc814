#pragma once

#include <memory>
#include <phongcl/context.hpp>
#include <phongcl/export.hpp>
#include <phongcl/types.hpp>
#include <string>
#include <vector>

namespace phongcl {

// Indices (as in list_devices()) of every device on the platform of device `device_index`.
// With PoCL's remote driver (PoCL 4 and later) the devices of other machines are on that
// platform too (docs/api.md).
PHONGCL_API std::vector<int> platform_device_indices(int device_index);

// "all": every device on the platform of the default device; else a comma-separated list
// of indices, e.g. "0,1" (an index may repeat: two contexts on one device).
PHONGCL_API std::vector<int> parse_device_list(const std::string& text);

// Rows [first_row, first_row + rows) of a frame.
struct RowBand {
  int first_row = 0;
  int rows = 0;
};

// A frame of `height` rows cut into one band per weight, in proportion to the weights, in
// whole steps of 16 rows (a default culling tile: each band's tiles are the frame's), the
// rows that fill no step going to the last band; a band may be empty. How a DeviceGroup
// splits a frame by its devices' speeds, and the tool's --split-frame over MPI ranks.
PHONGCL_API std::vector<RowBand> split_rows(int height, const std::vector<double>& weights);

// Several devices shading one frame together: each frame is cut into bands of whole rows,
// one per device, sized by the speed (pixels per second) each device showed on the
// previous frames, shaded at the same time and put back together. Every pixel is shaded
// independently of the others, so the image is bit-identical to one device's.
class PHONGCL_API DeviceGroup {
 public:
  DeviceGroup();  // the default device alone, as Context() picks it
  explicit DeviceGroup(const std::vector<int>& device_indices);
  ~DeviceGroup();
  DeviceGroup(DeviceGroup&&) noexcept;
  DeviceGroup& operator=(DeviceGroup&&) noexcept;

  std::size_t size() const;
  Context& context(std::size_t member);

  // Safe to call from several threads at once.
  Image shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options = {});
  // The same into `image`; returns the statistics of its bands (ShadeStats: pairs summed,
  // each stage's time that of the slowest band, as they run at the same time).
  ShadeStats shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options,
                   Image& image);

  // Rows of the last shaded frame that each member got, in member order.
  std::vector<int> last_band_rows() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace phongcl
