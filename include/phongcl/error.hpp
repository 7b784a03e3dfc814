#pragma once

#include <phongcl/export.hpp>
#include <stdexcept>
#include <string>

namespace phongcl {

// The one exception type of the library. `code()` is the OpenCL error code (0 when the
// problem is with the input, not with OpenCL); a failed kernel build carries its log.
class PHONGCL_API Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, int opencl_code = 0, std::string build_log = {});

  int code() const noexcept { return opencl_code_; }
  const std::string& build_log() const noexcept { return build_log_; }

 private:
  int opencl_code_;
  std::string build_log_;
};

// "CL_OUT_OF_RESOURCES" for -5, "CL_UNKNOWN_ERROR(<code>)" for codes it does not know.
PHONGCL_API std::string opencl_error_name(int opencl_code);

}  // namespace phongcl
