#include "devices.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

namespace phongcl {
namespace {

// getInfo strings may carry the terminating NUL.
std::string without_nul(std::string text) {
  while (!text.empty() && text.back() == '\0') text.pop_back();
  return text;
}

std::string lowercase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return text;
}

// The platform's name and its cl_khr_icd suffix ("POCL", "INTEL"), lowercase: what
// PLATFORM of PLATFORM:N may abbreviate. PoCL's name ("Portable Computing Language") does
// not start with "pocl"; its suffix does.
struct PlatformNames {
  std::string name;
  std::string suffix;  // empty where the platform has none
};

PlatformNames platform_names(cl_platform_id platform) {
  PlatformNames names;
  names.name = lowercase(without_nul(cl::Platform(platform).getInfo<CL_PLATFORM_NAME>()));
  char suffix[64] = {};
  if (clGetPlatformInfo(platform, CL_PLATFORM_ICD_SUFFIX_KHR, sizeof suffix - 1, suffix, nullptr) ==
      CL_SUCCESS) {
    names.suffix = lowercase(suffix);
  }
  return names;
}

bool starts_with(const std::string& text, const std::string& prefix) {
  return !prefix.empty() && text.compare(0, prefix.size(), prefix) == 0;
}

// A whole decimal number in [0, 1e6], else -1.
long parse_index(const std::string& text) {
  if (text.empty() || !std::all_of(text.begin(), text.end(),
                                   [](unsigned char c) { return std::isdigit(c) != 0; })) {
    return -1;
  }
  return text.size() > 7 ? -1 : std::strtol(text.c_str(), nullptr, 10);
}

cl_platform_id platform_of(const cl::Device& device) {
  return device.getInfo<CL_DEVICE_PLATFORM>();
}

bool is_cpu(const cl::Device& device) {
  return (device.getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_CPU) != 0;
}

// What pin_pocl_workers_by_default did, for pocl_worker_placement().
std::string& worker_placement() {
  static std::string placement;
  return placement;
}

void pin_pocl_workers_by_default() {
  for (const char* chosen :
       {"POCL_AFFINITY", "POCL_MAX_PTHREAD_COUNT", "POCL_PTHREAD_MIN_THREADS"}) {
    if (const char* value = std::getenv(chosen); value != nullptr) {
      worker_placement() = std::string("as the environment says (") + chosen + "=" + value + ")";
      return;
    }
  }
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0 ||
      !pocl_pinning_is_safe(sysconf(_SC_NPROCESSORS_ONLN), allowed)) {
    worker_placement() = "not pinned: the process may not run on every CPU";
    return;
  }
  setenv("POCL_AFFINITY", "1", 0);
  worker_placement() = "pinned one to a CPU (POCL_AFFINITY=1, phongcl's default)";
}

// Once, before the first platform query starts PoCL.
void decide_pinning() {
  static std::once_flag decided;
  std::call_once(decided, pin_pocl_workers_by_default);
}

}  // namespace

std::string pocl_worker_placement() {
  decide_pinning();
  return worker_placement();
}

bool pocl_pinning_is_safe(long online, const cpu_set_t& allowed) {
  if (online < 1 || online > CPU_SETSIZE) return false;
  for (long cpu = 0; cpu < online; ++cpu) {
    if (!CPU_ISSET(std::size_t(cpu), &allowed)) return false;
  }
  return true;
}

std::vector<cl::Device> all_opencl_devices() {
  decide_pinning();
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

DeviceInfo describe_device(const std::vector<cl::Device>& devices, int index) {
  try {
    const cl::Device& device = devices.at(std::size_t(index));
    DeviceInfo info;
    info.index = index;
    const cl_platform_id platform = platform_of(device);
    const PlatformNames names = platform_names(platform);
    const long on_platform =
        std::count_if(devices.begin(), devices.begin() + index,
                      [&](const cl::Device& d) { return platform_of(d) == platform; });
    info.selector =
        (names.suffix.empty() ? names.name.substr(0, names.name.find(' ')) : names.suffix) + ":" +
        std::to_string(on_platform);
    info.platform = without_nul(cl::Platform(platform).getInfo<CL_PLATFORM_NAME>());
    info.name = without_nul(device.getInfo<CL_DEVICE_NAME>());
    info.version = without_nul(device.getInfo<CL_DEVICE_VERSION>());
    info.driver_version = without_nul(device.getInfo<CL_DRIVER_VERSION>());
    info.is_cpu = is_cpu(device);
    info.has_fp64 = device.getInfo<CL_DEVICE_EXTENSIONS>().find("cl_khr_fp64") != std::string::npos;
    info.compute_units = device.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
    info.global_memory_bytes = device.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
    info.max_allocation_bytes = device.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
    return info;
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "querying device " + std::to_string(index));
  }
}

std::vector<DeviceInfo> list_devices() {
  std::vector<cl::Device> devices = all_opencl_devices();
  std::vector<DeviceInfo> infos;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    infos.push_back(describe_device(devices, static_cast<int>(i)));
  }
  return infos;
}

int device_index(const std::string& name) {
  const std::size_t colon = name.find(':');
  if (colon == std::string::npos) {
    const long index = parse_index(name);
    if (index < 0) {
      throw Error("device '" + name +
                  "': expected an index such as 0 or PLATFORM:N such as pocl:0");
    }
    return int(index);  // checked against the devices where it is opened
  }
  const std::string platform = lowercase(name.substr(0, colon));
  const long wanted = parse_index(name.substr(colon + 1));
  if (platform.empty() || wanted < 0) {
    throw Error("device '" + name + "': expected PLATFORM:N such as pocl:0 or intel:0");
  }
  try {
    const std::vector<cl::Device> devices = all_opencl_devices();
    cl_platform_id chosen = nullptr;
    long seen = 0;
    for (std::size_t i = 0; i < devices.size(); ++i) {
      const cl_platform_id own = platform_of(devices[i]);
      if (chosen == nullptr) {
        const PlatformNames names = platform_names(own);
        if (starts_with(names.name, platform) || starts_with(names.suffix, platform)) chosen = own;
      }
      if (own == chosen && seen++ == wanted) return int(i);
    }
    throw Error("device '" + name + "': " +
                (chosen == nullptr ? "no OpenCL platform's name starts with '" + platform + "'"
                                   : "that platform has " + std::to_string(seen) + " device(s)") +
                " ('phongcl info' lists them)");
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "looking up device '" + name + "'");
  }
}

int default_device_index() {
  if (const char* chosen = std::getenv("PHONGCL_DEVICE"); chosen != nullptr && *chosen != '\0') {
    try {
      return device_index(chosen);
    } catch (const Error& error) {
      throw Error(std::string("PHONGCL_DEVICE: ") + error.what(), error.code());
    }
  }
  try {
    // PoCL first, then any CPU (docs/building.md, "Intel's OpenCL CPU runtime", gives the
    // measurement behind the choice).
    const std::vector<cl::Device> devices = all_opencl_devices();
    int first_cpu = -1;
    for (std::size_t i = 0; i < devices.size(); ++i) {
      if (!is_cpu(devices[i])) continue;
      if (platform_names(platform_of(devices[i])).suffix == "pocl") return int(i);
      if (first_cpu < 0) first_cpu = int(i);
    }
    return std::max(first_cpu, 0);
  } catch (const cl::Error& error) {
    rethrow_opencl(error, "choosing the default device");
  }
}

}  // namespace phongcl
