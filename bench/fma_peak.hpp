#pragma once

namespace phongcl::bench {

struct FmaPeak {
  double gflops = 0;   // sustained fused-multiply-add rate, 2 flops per FMA lane
  double seconds = 0;  // kernel time of the best run
};

// Runs kernels/fma_peak.cl on the device phongcl::Context picks by default (PHONGCL_DEVICE,
// else the default device) and keeps the best of `runs` runs.
FmaPeak measure_fma_peak(int runs = 3);

}  // namespace phongcl::bench
