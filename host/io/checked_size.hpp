// Private helper: size arithmetic that cannot overflow silently.
#pragma once

#include <cstddef>
#include <phongcl/error.hpp>
#include <string>

namespace phongcl::detail {

// a * b, or Error "<where>: <what> overflows" when the product does not fit a size_t.
inline std::size_t checked_multiply(std::size_t a, std::size_t b, const std::string& where,
                                    const std::string& what) {
  std::size_t product = 0;
  if (__builtin_mul_overflow(a, b, &product)) throw Error(where + ": " + what + " overflows");
  return product;
}

}  // namespace phongcl::detail
