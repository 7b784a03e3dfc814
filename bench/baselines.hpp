// The "strongest plain C++ a user would write instead" of phongcl: the docs/model.md model
// in float over the G-buffer planes, once as a scalar single-thread loop and once as the
// same loop under `#pragma omp parallel for simd`. Both are compiled with -O3
// -march=native -ffast-math -fopenmp (bench/CMakeLists.txt) and are what the benchmark
// measures phongcl against.
#pragma once

#include <phongcl/types.hpp>

namespace phongcl::bench {

// An image with the planes R, G, B that the baselines write (as Context::shade gives).
Image make_rgb_image(int width, int height);

// Shade `gbuffer` into `out` (from make_rgb_image, same size). The scene must be valid
// and every material index in range (as phongcl checks before shading).
void shade_baseline_scalar(const GBuffer& gbuffer, const Scene& scene, Image& out);
void shade_baseline_openmp_simd(const GBuffer& gbuffer, const Scene& scene, Image& out);
// The literal form: the scalar loop under `#pragma omp parallel for simd`. GCC 12
// does not vectorize it (the light loop inside), so it runs the scalar loop on each core.
void shade_baseline_openmp_literal(const GBuffer& gbuffer, const Scene& scene, Image& out);

}  // namespace phongcl::bench
