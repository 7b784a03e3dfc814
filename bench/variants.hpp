// What the benchmarks time: the three phongcl modes, the plain C++ baselines and the
// Halide peer (where Halide is installed), run on the same input, with the flop count that
// turns their rates into GFLOP/s.
#pragma once

#include <phongcl/phongcl.hpp>
#include <phongcl/testing/measure.hpp>
#include <string>
#include <vector>

#include "halide_baseline.hpp"

namespace phongcl::bench {

enum class Variant {
  reference,
  precise,
  fast,
  baseline_scalar,
  baseline_openmp_literal,  // `parallel for simd` over pixels, literally
  baseline_openmp_simd,     // the form GCC vectorizes: SIMD over blocks of pixels
  halide_pow,               // Halide 14, Halide::pow and 1 / sqrt
  halide_fast_pow           // Halide 14, Halide::fast_pow and fast_inverse_sqrt
};
// Every variant this build has, reference first (the Halide ones only with Halide).
const std::vector<Variant>& all_variants();
std::string to_string(Variant variant);
bool is_phongcl(Variant variant);  // reference, precise or fast

// Flops per pixel·light, counted from docs/model.md with the per-pixel work (unit normal,
// unit vector to the observer, ka * sum of intensities, the kd and ks products) outside
// the light loop; one flop per add, subtract, multiply, sqrt or division, none for compares
// and max, and pow counted as 3 (log2, multiply, exp2):
//   l = r_m - p: 3; |l|^2: 5; 1/|l| (sqrt, division): 2; l / |l|: 3; cn = n.l: 5;
//   k = 2 cn n - l: 7; cr = k.v: 5; max(cr, 0)^alpha: 3;
//   diffuse and specular sums += weight * I_m (3 channels each): 12.
// The range falloff is not counted: the benchmark's lights have no range.
constexpr double flops_per_pixel_light = 45;

// libgomp's threads spin for a while after each parallel region unless OMP_WAIT_POLICY
// says otherwise, and on 2 cores that spinning takes the CPU from whichever variant is
// timed next (at 128 x 128 it doubled Halide's and phongcl's times). Where the variable is
// unset, re-executes the program with OMP_WAIT_POLICY=passive (libgomp reads it once, at
// load); returns if it is set or the re-execution fails.
void run_with_passive_openmp_waits(char** argv);

// Spheres on a ground plane, `lights` lights, `size` x `size` pixels; one material, or
// `materials` of different colours and shininess in bands across the scene.
SceneAndGBuffer make_input(int size, int lights, float shininess, int materials = 1);

// How a run is timed. Whole: a steady clock around one whole call (for phongcl a
// Context::shade, culling, transfers, kernel and read-back; for the baselines and Halide
// their one function). Kernel: for phongcl the shading kernel's device time
// (detail::time_kernel, profiling events); the others have no kernel of their own and are
// timed whole. Whole into: a whole call into the same output image every time, its memory
// reused (relighting one G-buffer frame after frame).
enum class Timing { whole, whole_into, kernel };

// Runs variants on inputs.
class Runner {
 public:
  Runner();
  // Seconds of each of `repeat` timed runs, after one untimed run if `warm_up`; `output`
  // gets the last run's image. `halide_schedule`: which of halide_schedules() the Halide
  // variants run.
  std::vector<double> time(Variant variant, const SceneAndGBuffer& input, int repeat, Image& output,
                           bool warm_up = true, Timing timing = Timing::kernel,
                           int halide_schedule = 0);
  const DeviceInfo& device() const { return context_.device(); }
  DeviceSettings settings() const { return context_.settings(); }

 private:
  Context context_;
  std::vector<HalideShader> halide_pow_, halide_fast_pow_;  // one per schedule
};

using phongcl::median;  // phongcl/testing/measure.hpp

}  // namespace phongcl::bench
