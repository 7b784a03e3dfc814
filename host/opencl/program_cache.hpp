#pragma once

#include <string>

#include "opencl.hpp"

namespace phongcl {

// One OpenCL context per device for the whole process, so that programs built for it
// serve every phongcl::Context on that device.
cl::Context shared_context(const cl::Device& device);

// The program built from `source` with `options` for `device` in its shared context:
// built on first use, then served from a mutex-guarded cache. A failed build throws
// Error carrying the build log.
cl::Program cached_program(const cl::Device& device, const char* source,
                           const std::string& options);

}  // namespace phongcl
