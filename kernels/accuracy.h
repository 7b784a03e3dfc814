// The accuracy budget, shared by the host and the kernel like layout.h: each mode's bound
// (docs/model.md) and the shares of it that the kernel spends on skipped or cheaper work.
// Plain #defines, valid C++ and OpenCL C alike (the kernel's shares as float literals);
// cmake/embed_kernels.cmake puts this file in place of phong.cl's #include.
#ifndef PHONGCL_ACCURACY_H
#define PHONGCL_ACCURACY_H

// The largest relative error of any channel of any pixel against the double-precision
// reference (mode_error_bound), measured against max(|reference|, PHONGCL_ERROR_FLOOR times
// the image's largest value), so that a channel near zero beside bright ones is not held
// to a relative bound that no float can meet (compare_images).
#define PHONGCL_PRECISE_BOUND 1e-5
#define PHONGCL_FAST_BOUND 1e-3
#define PHONGCL_ERROR_FLOOR 1e-6

// Lobe values below LOBE_FLOOR * min_c(ka_c / ks_c) are not evaluated (kernels/phong.cl):
// all skipped terms stay below this share of the ambient part. Precise: one float rounding
// (2^-24); fast: a tenth of its bound.
#define PHONGCL_PRECISE_LOBE_FLOOR 0x1p-24f
#define PHONGCL_FAST_LOBE_FLOOR 1e-4f

// The share of a pixel's error that a spot cone's float rounding may take before the cone
// factor is recomputed exactly: a tenth of each mode's bound.
#define PHONGCL_PRECISE_CONE_BUDGET 1e-6f
#define PHONGCL_FAST_CONE_BUDGET 1e-4f

// Precise: the share of a pixel's error that the float lobe may take before s = 1 -
// cos(theta_r) is recomputed in double (or float-float): a tenth of the bound.
#define PHONGCL_PRECISE_LOBE_BUDGET 1e-6f

// A lobe raised to a shininess alpha shared by every material, a whole or half number, by
// a multiplication chain and a square root (-DSHININESS_HALVES) carries at most alpha + 6
// roundings of its own (the chain's, and a square root from a refined 1/sqrt estimate):
// chains only up to these shininesses, longer ones take log and exp.
#define PHONGCL_PRECISE_LONGEST_CHAIN 32
#define PHONGCL_FAST_LONGEST_CHAIN 1024
// That share of the lobe for the longest chain `longest`.
#define PHONGCL_CHAIN_SHARE(longest) (((longest) + 6) * 0x1p-24)

#endif
