#pragma once

#include <sched.h>

#include <phongcl/context.hpp>
#include <vector>

#include "opencl.hpp"

namespace phongcl {

// Every device of every platform, in list_devices() order. The first call pins PoCL's
// worker threads where that is safe (pin_pocl_workers_by_default).
std::vector<cl::Device> all_opencl_devices();

// PoCL's CPU device wakes its worker threads for every kernel, and left to the kernel's
// scheduler both often stay on one core for a whole process: a 128x128 shade then takes
// 1.5-2x as long (about half of the processes here). POCL_AFFINITY=1 pins worker i to CPU
// i; PoCL aborts the process if that pinning fails. So it is set before OpenCL starts
// only where the user set neither POCL_AFFINITY nor a thread count, and the process may
// run on every online CPU (`online`, `allowed` as sysconf and sched_getaffinity give them).
bool pocl_pinning_is_safe(long online, const cpu_set_t& allowed);
// devices[index] described (its selector counts the devices of its platform in `devices`).
DeviceInfo describe_device(const std::vector<cl::Device>& devices, int index);
// The device index to use: PHONGCL_DEVICE if set, else the default of Context().
int default_device_index();

}  // namespace phongcl
