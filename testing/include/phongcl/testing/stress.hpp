// The stress cases, for the tests and `phongcl stress`: library phongcl_testing
// (testing/), neither in libphongcl nor installed.
#pragma once

#include <phongcl/compare.hpp>
#include <phongcl/context.hpp>
#include <phongcl/types.hpp>
#include <string>
#include <vector>

namespace phongcl {

// Adversarial inputs for the accuracy bounds of docs/model.md, accuracy: extreme scales, normal
// lengths, degenerate geometry, shininess, grazing lights, many lights, extreme
// intensities, large offsets and background encodings.
struct StressCase {
  std::string family;  // e.g. "scale"
  std::string name;    // e.g. "positions x 1e-20"
  GBuffer gbuffer;
  Scene scene;
  bool bounded = true;  // false: reported, not held to the bound (shininess above 1000)
};

std::vector<StressCase> stress_cases();

struct StressResult {
  std::string family, name;
  Mode mode = Mode::precise;
  bool bounded = true;
  ErrorStats error;  // against mode reference on the same device

  // Within the mode's bound and without a non-finite value where the reference is finite.
  bool passed() const;
};

// Shades every case in each mode and measures it against `reference`.
std::vector<StressResult> run_stress(Context& context, const std::vector<Mode>& modes);

}  // namespace phongcl
