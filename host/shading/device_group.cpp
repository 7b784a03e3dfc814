#include <algorithm>
#include <chrono>
#include <future>
#include <mutex>
#include <phongcl/device_group.hpp>
#include <phongcl/error.hpp>

#include "bands.hpp"
#include "devices.hpp"

namespace phongcl {
namespace {

bool planes_have_frame_size(const GBuffer& gbuffer) {
  return gbuffer.width > 0 && gbuffer.height > 0 && gbuffer.planes_match_size();
}

}  // namespace

std::vector<int> platform_device_indices(int device_index) {
  const std::vector<DeviceInfo> devices = list_devices();
  if (device_index < 0 || std::size_t(device_index) >= devices.size()) {
    throw Error("device " + std::to_string(device_index) + " does not exist (there are " +
                std::to_string(devices.size()) + "; list_devices() lists them)");
  }
  std::vector<int> indices;
  for (const DeviceInfo& device : devices) {
    if (device.platform == devices[std::size_t(device_index)].platform) {
      indices.push_back(device.index);
    }
  }
  return indices;
}

std::vector<int> parse_device_list(const std::string& text) {
  if (text == "all") return platform_device_indices(default_device_index());
  std::vector<int> indices;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    try {
      indices.push_back(device_index(text.substr(begin, end - begin)));
    } catch (const Error& error) {
      throw Error("device list '" + text + "': expected 'all' or devices such as 0,1 or " +
                      "pocl:0,pocl:1 (" + error.what() + ")",
                  error.code());
    }
    begin = end + 1;
  }
  return indices;
}

struct DeviceGroup::Impl {
  std::vector<Context> members;
  mutable std::mutex mutex;
  std::vector<double> speeds;  // pixels per second, smoothed; guarded by mutex
  std::vector<bool> measured;  // guarded by mutex
  std::vector<int> last_rows;  // guarded by mutex

  // The measured speeds; a member not measured yet (it got no rows so far) counts as the
  // mean of those measured, so that it gets a share and a measurement.
  std::vector<double> balancing_speeds() const {
    double measured_sum = 0;
    int measured_count = 0;
    for (std::size_t member = 0; member < speeds.size(); ++member) {
      if (measured[member]) {
        measured_sum += speeds[member];
        ++measured_count;
      }
    }
    const double assumed = measured_count > 0 ? measured_sum / measured_count : 1.0;
    std::vector<double> result = speeds;
    for (std::size_t member = 0; member < speeds.size(); ++member) {
      if (!measured[member]) result[member] = assumed;
    }
    return result;
  }
};

DeviceGroup::DeviceGroup(const std::vector<int>& device_indices) : impl_(std::make_unique<Impl>()) {
  if (device_indices.empty()) throw Error("a device group needs at least one device");
  for (int index : device_indices) impl_->members.emplace_back(index);
  impl_->speeds.assign(device_indices.size(), 0.0);
  impl_->measured.assign(device_indices.size(), false);
  impl_->last_rows.assign(device_indices.size(), 0);
}

DeviceGroup::DeviceGroup() : DeviceGroup(std::vector<int>{default_device_index()}) {}

DeviceGroup::~DeviceGroup() = default;
DeviceGroup::DeviceGroup(DeviceGroup&&) noexcept = default;
DeviceGroup& DeviceGroup::operator=(DeviceGroup&&) noexcept = default;

std::size_t DeviceGroup::size() const { return impl_->members.size(); }

Context& DeviceGroup::context(std::size_t member) { return impl_->members.at(member); }

std::vector<int> DeviceGroup::last_band_rows() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->last_rows;
}

Image DeviceGroup::shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options) {
  Image image;
  shade(gbuffer, scene, options, image);
  return image;
}

ShadeStats DeviceGroup::shade(const GBuffer& gbuffer, const Scene& scene,
                              const ShadeOptions& options, Image& image) {
  // One member, or a G-buffer that cannot be cut: the first member shades it whole (and
  // reports what is wrong with it).
  if (size() == 1 || !planes_have_frame_size(gbuffer)) {
    const ShadeStats stats = impl_->members.front().shade(gbuffer, scene, options, image);
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->last_rows.assign(size(), 0);
    impl_->last_rows.front() = gbuffer.height;
    return stats;
  }
  // Before any member starts. Each band's shade checks its pixels, naming them by their
  // row in the frame (GBuffer::first_row): no pass over the whole frame here.
  validate_scene(scene);

  std::vector<RowBand> bands;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    bands = split_rows(gbuffer.height, impl_->balancing_speeds());
  }
  struct BandResult {
    Image image;
    double seconds = 0;
    ShadeStats stats;
  };
  auto shade_band = [&](std::size_t member) {
    const auto start = std::chrono::steady_clock::now();
    BandResult result;
    result.stats = impl_->members[member].shade(
        gbuffer.rows(bands[member].first_row, bands[member].rows), scene, options, result.image);
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };
  std::vector<std::future<BandResult>> results(size());
  for (std::size_t member = 0; member < size(); ++member) {
    if (bands[member].rows > 0)
      results[member] = std::async(std::launch::async, shade_band, member);
  }

  image.channels.clear();  // the first band pasted shapes it, in the memory it has
  ShadeStats stats;
  std::vector<double> seconds(size(), 0);
  for (std::size_t member = 0; member < size(); ++member) {
    if (!results[member].valid()) continue;
    const BandResult band = results[member].get();
    seconds[member] = band.seconds;
    detail::add_parallel_band(stats, band.stats);
    detail::paste_band(band.image, bands[member], gbuffer.width, gbuffer.height, image);
  }

  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (std::size_t member = 0; member < size(); ++member) {
    const int rows = bands[member].rows;
    impl_->last_rows[member] = rows;
    if (rows == 0 || seconds[member] <= 0) continue;
    const double speed = double(rows) * double(gbuffer.width) / seconds[member];
    // Smoothed, so that one slow frame (a busy machine) does not swing the split.
    impl_->speeds[member] = impl_->measured[member] ? 0.5 * (impl_->speeds[member] + speed) : speed;
    impl_->measured[member] = true;
  }
  return stats;
}

}  // namespace phongcl
