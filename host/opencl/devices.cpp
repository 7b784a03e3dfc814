#include "devices.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

namespace phongcl {

std::vector<cl::Device> all_opencl_devices() {
  std::vector<cl::Platform> platforms;
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error&) {
    platforms.clear();  // the ICD loader reports "no platform" as an error
  }
  std::vector<cl::Device> devices;
  for (const cl::Platform& platform : platforms) {
    std::vector<cl::Device> platform_devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &platform_devices);
    } catch (const cl::Error&) {
      continue;  // a platform without devices
    }
    devices.insert(devices.end(), platform_devices.begin(), platform_devices.end());
  }
  if (devices.empty()) {
    // The ICD loader says nothing of why it loaded no driver. Loading one takes a few
    // file descriptors at once: where the process may open few more (ulimit -n), that is
    // why, and installing a driver would not cure it.
    int probes[16], opened = 0, error = 0;
    for (int& fd : probes) {
      if ((fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC)) < 0) {
        error = errno;
        break;
      }
      ++opened;
    }
    for (int i = 0; i < opened; ++i) ::close(probes[i]);
    if (error == EMFILE || error == ENFILE) {
      struct rlimit limit {};
      ::getrlimit(RLIMIT_NOFILE, &limit);
      throw Error("no OpenCL device found: the OpenCL drivers could not be loaded with " +
                      std::to_string(opened) + " more files open at most (" + std::strerror(error) +
                      "; the limit is " + std::to_string(limit.rlim_cur) +
                      " open files, see ulimit -n)",
                  CL_DEVICE_NOT_FOUND);
    }
    throw Error(
        "no OpenCL device found: install an OpenCL driver, for example PoCL for CPUs "
        "(Debian: apt-get install pocl-opencl-icd)",
        CL_DEVICE_NOT_FOUND);
  }
  return devices;
}

DeviceInfo describe_device(const cl::Device& device, int index) {
  try {
    DeviceInfo info;
    info.index = index;
    info.platform = cl::Platform(device.getInfo<CL_DEVICE_PLATFORM>()).getInfo<CL_PLATFORM_NAME>();
    info.name = device.getInfo<CL_DEVICE_NAME>();
    info.version = device.getInfo<CL_DEVICE_VERSION>();
    info.driver_version = device.getInfo<CL_DRIVER_VERSION>();
    info.is_cpu = (device.getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_CPU) != 0;
    info.has_fp64 = device.getInfo<CL_DEVICE_EXTENSIONS>().find("cl_khr_fp64") != std::string::npos;
    info.compute_units = device.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
    info.global_memory_bytes = device.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
    info.max_allocation_bytes = device.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
    // getInfo strings may carry the terminating NUL.
    for (std::string* text : {&info.platform, &info.name, &info.version, &info.driver_version}) {
      while (!text->empty() && text->back() == '\0') text->pop_back();
    }
    return info;
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "querying device " + std::to_string(index));
  }
}

std::vector<DeviceInfo> list_devices() {
  std::vector<cl::Device> devices = all_opencl_devices();
  std::vector<DeviceInfo> infos;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    infos.push_back(describe_device(devices[i], static_cast<int>(i)));
  }
  return infos;
}

int default_device_index() {
  if (const char* chosen = std::getenv("PHONGCL_DEVICE"); chosen != nullptr && *chosen != '\0') {
    char* end = nullptr;
    long index = std::strtol(chosen, &end, 10);
    if (*end != '\0' || index < 0 || index > 1'000'000) {
      throw Error(std::string("PHONGCL_DEVICE='") + chosen + "' is not a device index");
    }
    return static_cast<int>(index);
  }
  std::vector<cl::Device> devices = all_opencl_devices();
  for (std::size_t i = 0; i < devices.size(); ++i) {
    if (devices[i].getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_CPU) return static_cast<int>(i);
  }
  return 0;
}

}  // namespace phongcl
