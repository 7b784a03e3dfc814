// The peer a user would write instead of OpenCL: the Phong model (docs/model.md) in
// Halide 14, on the G-buffer planes in place, the way a Halide user schedules it (x
// vectorized by the native width, rows in parallel, lights as an RDom), compiled ahead of
// time by bench/halide_phong_generator.cpp. Built only where Halide is installed
// (PHONGCL_HAVE_HALIDE).
#pragma once

#include <phongcl/types.hpp>
#include <string>
#include <vector>

namespace phongcl::bench {

// The schedules the peer was compiled with (bench/halide_phong_generator.cpp), in order:
// "pairs", "vectors16" and the autoschedulers that Debian's Halide has.
std::vector<std::string> halide_schedules();

class HalideShader {
 public:
  // `fast`: Halide::fast_pow and fast_inverse_sqrt instead of pow and 1 / sqrt;
  // `schedule`: an index into halide_schedules().
  HalideShader(bool fast, int schedule);
  std::string schedule_name() const;

  // One whole call: a new R, G, B image of the G-buffer's size. Point lights without range
  // and shininess > 0 only (what the benchmark inputs have).
  Image shade(const GBuffer& gbuffer, const Scene& scene);
  // The same into `out`, whose memory is reused where it has the right size.
  void shade(const GBuffer& gbuffer, const Scene& scene, Image& out);

 private:
  bool fast_;
  int schedule_;
};

}  // namespace phongcl::bench
