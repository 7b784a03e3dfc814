#pragma once

#include <phongcl/context.hpp>
#include <vector>

#include "opencl.hpp"

namespace phongcl {

// Every device of every platform, in list_devices() order.
std::vector<cl::Device> all_opencl_devices();
// devices[index] described (its selector counts the devices of its platform in `devices`).
DeviceInfo describe_device(const std::vector<cl::Device>& devices, int index);
// The device index to use: PHONGCL_DEVICE if set, else the default of Context().
int default_device_index();

}  // namespace phongcl
