// The one place that includes the OpenCL C++ bindings, with the versions set
// explicitly (also passed by CMake) and exceptions on.
#pragma once

#ifndef CL_HPP_ENABLE_EXCEPTIONS
#define CL_HPP_ENABLE_EXCEPTIONS
#endif
#ifndef CL_HPP_TARGET_OPENCL_VERSION
#define CL_HPP_TARGET_OPENCL_VERSION 120
#endif
#ifndef CL_HPP_MINIMUM_OPENCL_VERSION
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#endif

#include <CL/opencl.hpp>
#include <phongcl/error.hpp>
#include <string>

namespace phongcl {

// Rethrows a cl::Error as phongcl::Error, naming the failed call and the code.
[[noreturn]] inline void rethrow_opencl(const cl::Error& error, const std::string& doing) {
  throw Error(doing + ": " + error.what() + " failed with " + opencl_error_name(error.err()),
              error.err());
}

}  // namespace phongcl
