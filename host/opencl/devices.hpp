#pragma once

#include <phongcl/context.hpp>
#include <vector>

#include "opencl.hpp"

namespace phongcl {

// Every device of every platform, in list_devices() order.
std::vector<cl::Device> all_opencl_devices();
DeviceInfo describe_device(const cl::Device& device, int index);
// The device index to use: PHONGCL_DEVICE if set, else the first CPU device, else 0.
int default_device_index();

}  // namespace phongcl
