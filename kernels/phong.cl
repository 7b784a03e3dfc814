// Phong shading of a G-buffer (docs/model.md), WIDTH pixels per work-item.
//
// PoCL does not vectorize a per-pixel kernel with a light loop inside, so each
// work-item shades a vector of WIDTH pixels explicitly; positions and normals arrive
// as separate planes so that one vload fills a vector.
//
// Build options, set by host/shading/context.cpp:
//   -DREAL_DOUBLE       evaluate in double precision (mode reference; cl_khr_fp64)
//   -DWIDTH=n           pixels per work-item: 2, 4, 8 or 16 (default 16)
//   -DFAST              cheaper approximations (mode fast); needs WIDTH=16
//   -DSHININESS_HALVES=n  every material's shininess is n / 2 (1 <= n / 2 <= the mode's
//                       longest chain, accuracy.h): the lobe by a multiplication chain
//   -DWITH_AOV          also write the ambient, diffuse and specular parts
//   -DLIGHT_BLOCK=n     lights summed per partial sum (bounds accumulation error);
//                       default PHONGCL_LIGHT_BLOCK (kernels/layout.h)
//   -DNO_SPECULAR       every material has ks = 0: no lobe is evaluated at all
//   -DNO_MATERIAL_PLANE the G-buffer has no material plane (material_index unread)
//   -DLANE_REDUCTIONS   any/all through __builtin_reduce_or/and (PoCL)
//   -DRESCUE_IN_DOUBLE  precise mode on a device with cl_khr_fp64: the lobe's rescue
//                       (lobe_s_exact) in double instead of float-float
//   -DDIRECTIONAL_LIGHTS  some light is directional   } each absent: the scene has none,
//   -DSPOT_LIGHTS         some light is a spot         } and the light loop has no code
//   -DATTENUATION         some light is attenuated     } for it
//   -DAMBIENT_PASS, -DDIFFUSE_PASS, -DSPECULAR_PASS   per-pixel factors of ka, kd, ks
//                       (colour passes) in the *_pass_r/g/b planes
//
// Pixels are laid out in rows padded to whole vectors (row_vectors vectors a row), so a
// vector never straddles two rows, and each tile of 2^tile_shift x 2^tile_rows_shift pixels
// has its own list of the lights that can reach it (host/shading/culling.cpp).

#include "layout.h"
#include "accuracy.h"

// Every option has a default, so the file also builds on its own (e.g. clang -x cl -I kernels).
#ifndef WIDTH
#define WIDTH 16
#endif
#ifndef LIGHT_BLOCK
#define LIGHT_BLOCK PHONGCL_LIGHT_BLOCK
#endif

// Every helper is inlined into the kernel. Left to itself, PoCL 3.1 on a CPU without
// AVX-512 keeps helpers with float16 arguments out of line, and each call passes its
// vectors through memory (the "changes the ABI" warnings): inlining them all made precise
// 1.5x faster on an AVX2 EPYC, the same on AVX-512 (docs/benchmarks.md).
#define HELPER static inline __attribute__((always_inline))

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)

// Type names are macros so that they can be pasted into vector and conversion names.
#ifdef REAL_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#define REAL double
#define MASK_LANE long  // what comparisons of double vectors return
#define REAL_MIN DBL_MIN
#define REAL_MAX DBL_MAX
#else
#define REAL float
#define MASK_LANE int
#define REAL_MIN FLT_MIN
#define REAL_MAX FLT_MAX
#endif
#define REALV CAT(REAL, WIDTH)
#define MASKV CAT(MASK_LANE, WIDTH)

typedef REAL real;
typedef REALV realv;
typedef MASKV maskv;
typedef CAT(int, WIDTH) intv;

#define LOAD_PLANE(plane, index) CAT(convert_, REALV)(CAT(vload, WIDTH)(index, plane))
#define STORE_PLANE(value, plane, index) \
  CAT(vstore, WIDTH)(CAT(convert_float, WIDTH)(value), index, plane)
#define TO_MASK(int_mask) CAT(convert_, MASKV)(int_mask)

// Squared lengths inside this range neither overflow nor lose precision to underflow,
// so the plain formula is exact enough; outside it vectors are rescaled first.
#define SAFE_SQUARED_MIN (REAL_MIN * (real)0x1p+24)
#define SAFE_SQUARED_MAX (REAL_MAX * (real)0x1p-24)

typedef struct {
  realv x, y, z;
} vec3v;

// Whether any / every lane of a comparison result is true. PoCL 3.1 expands the any()
// and all() builtins into a test and branch per lane; one OR/AND reduction of the
// sign bits is far cheaper in the light loop. The host asks for it (-DLANE_REDUCTIONS)
// only where the compiler is known to lower it natively (PoCL); elsewhere, Oclgrind
// and other implementations among them, the standard builtins serve.
#ifdef LANE_REDUCTIONS
HELPER bool any_lane(maskv m) { return __builtin_reduce_or(m) < 0; }
HELPER bool all_lanes(maskv m) { return __builtin_reduce_and(m) < 0; }
#else
HELPER bool any_lane(maskv m) { return any(m); }
HELPER bool all_lanes(maskv m) { return all(m); }
#endif

#define LIGHT_STRIDE PHONGCL_LIGHT_STRIDE
#define SHAPE_STRIDE PHONGCL_SHAPE_STRIDE
#define MATERIAL_STRIDE PHONGCL_MATERIAL_STRIDE
#define MATERIAL_ENTRIES PHONGCL_MATERIAL_ENTRIES


// The hardware's estimates of 1/sqrt(x) and 1/x, where the kernel's vectors are whole
// registers of them: AVX-512's 14-bit ones for 16 floats, AVX's 12-bit ones for 8 (a float16
// is two of those). Elsewhere (and in the reference) there is none.
#if defined(__AVX512F__) && !defined(REAL_DOUBLE) && WIDTH == 16
#define HARDWARE_ESTIMATES
HELPER realv rsqrt_estimate(realv x) {
  return __builtin_ia32_rsqrt14ps512_mask(x, (realv)0, (ushort)0xffff);
}
HELPER realv rcp_estimate(realv x) {
  return __builtin_ia32_rcp14ps512_mask(x, (realv)0, (ushort)0xffff);
}
#elif defined(__AVX__) && !defined(REAL_DOUBLE) && WIDTH == 8
#define HARDWARE_ESTIMATES
HELPER realv rsqrt_estimate(realv x) { return __builtin_ia32_rsqrtps256(x); }
HELPER realv rcp_estimate(realv x) { return __builtin_ia32_rcpps256(x); }
#elif defined(__AVX__) && !defined(REAL_DOUBLE) && WIDTH == 16
#define HARDWARE_ESTIMATES
HELPER realv rsqrt_estimate(realv x) {
  return (realv)(__builtin_ia32_rsqrtps256(x.lo), __builtin_ia32_rsqrtps256(x.hi));
}
HELPER realv rcp_estimate(realv x) {
  return (realv)(__builtin_ia32_rcpps256(x.lo), __builtin_ia32_rcpps256(x.hi));
}
#endif

// 1/sqrt(x). PoCL 3.1 lowers rsqrt (and native_rsqrt) to a square root and a division,
// the two slowest instructions of the light loop; the hardware estimate refined by one
// Newton step is within about 2 ulps of 1/sqrt(x) from AVX-512's estimate, about 4 from
// AVX's, in fast and precise mode alike (the reference keeps double's rsqrt).
HELPER realv inverse_sqrt(realv x) {
#ifdef HARDWARE_ESTIMATES
  realv estimate = rsqrt_estimate(x);
  return estimate * fma(-0.5f * x, estimate * estimate, 1.5f);
#else
  return rsqrt(x);
#endif
}

HELPER realv dot3(vec3v a, vec3v b) {
  return fma(a.x, b.x, fma(a.y, b.y, a.z * b.z));
}

// v times 2^64 (exact) in lanes whose largest component is subnormal, where ldexp(1, e) or
// 1 / largest of the scalings below would overflow.
HELPER vec3v scaled_up_if_subnormal(vec3v v) {
  maskv subnormal = fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z))) < (realv)REAL_MIN;
  return (vec3v){select(v.x, v.x * (real)0x1p+64, subnormal),
                 select(v.y, v.y * (real)0x1p+64, subnormal),
                 select(v.z, v.z * (real)0x1p+64, subnormal)};
}

// Unit vector along v and |v|, without overflow or underflow for any finite v.
// Lanes where v == 0 get length 0 and a NaN direction; callers mask them. Each lane's
// result depends on that lane alone (the rescaled path is selected per lane), so a
// pixel shades the same whichever pixels share its vector.
HELPER vec3v normalize_with_length(vec3v v, realv* length) {
  realv squared = dot3(v, v);
  maskv safe = squared > SAFE_SQUARED_MIN & squared < SAFE_SQUARED_MAX;
  realv inverse = inverse_sqrt(squared);
  *length = squared * inverse;
  vec3v unit = {v.x * inverse, v.y * inverse, v.z * inverse};
  if (all_lanes(safe)) return unit;

  // Divide by the largest component first: the scaled squares lie in [1, 3] (a subnormal
  // vector scaled up first, its length scaled back).
  maskv subnormal = fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z))) < (realv)REAL_MIN;
  v = scaled_up_if_subnormal(v);
  realv largest = fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z)));
  realv scale = (realv)1 / largest;
  vec3v scaled = {v.x * scale, v.y * scale, v.z * scale};
  realv scaled_squared = dot3(scaled, scaled);
  realv scaled_inverse = inverse_sqrt(scaled_squared);
  realv scaled_length = select(largest * (scaled_squared * scaled_inverse), (realv)0, largest == 0);
  scaled_length = select(scaled_length, scaled_length * (real)0x1p-64, subnormal);
  *length = select(scaled_length, *length, safe);
  unit.x = select(scaled.x * scaled_inverse, unit.x, safe);
  unit.y = select(scaled.y * scaled_inverse, unit.y, safe);
  unit.z = select(scaled.z * scaled_inverse, unit.z, safe);
  return unit;
}

// Threshold below which |cos(theta_n)| is recomputed accurately (accurate_cos): the
// plain dot of two rounded unit vectors is off by up to ~4 float roundings in absolute
// terms, which is a large relative error of a small cosine (a diffuse-only pixel near
// the terminator).
#ifdef FAST
#define ACCURATE_COS_BELOW 3e-3f
#else
#define ACCURATE_COS_BELOW 5e-2f
#endif

// The G-buffer normal of a vector of pixels, (0, 0, 1) on background lanes.
HELPER vec3v raw_normal_of(size_t group, maskv geometry, __global const float* normal_x,
                                  __global const float* normal_y,
                                  __global const float* normal_z) {
  vec3v normal = {select((realv)0, LOAD_PLANE(normal_x, group), geometry),
                  select((realv)0, LOAD_PLANE(normal_y, group), geometry),
                  select((realv)1, LOAD_PLANE(normal_z, group), geometry)};
  return normal;
}

// a + b = sum + *error exactly (Knuth's TwoSum).
HELPER realv two_sum(realv a, realv b, realv* error) {
  realv sum = a + b;
  realv b_virtual = sum - a;
  *error = (a - (sum - b_virtual)) + (b - b_virtual);
  return sum;
}

// The G-buffer normal scaled exactly by a power of two to a largest component in [1, 2),
// and 1 / its length: what accurate_cos needs of a pixel, computed once per pixel.
typedef struct {
  vec3v normal;
  realv inverse_length;
} scaled_normal_t;

HELPER scaled_normal_t scaled_normal_of(vec3v raw_normal) {
  raw_normal = scaled_up_if_subnormal(raw_normal);
  realv scale =
      ldexp((realv)1, -ilogb(fmax(fabs(raw_normal.x), fmax(fabs(raw_normal.y), fabs(raw_normal.z)))));
  scaled_normal_t scaled;
  scaled.normal = (vec3v){raw_normal.x * scale, raw_normal.y * scale, raw_normal.z * scale};
  scaled.inverse_length = (realv)1 / sqrt(dot3(scaled.normal, scaled.normal));
  return scaled;
}

// cos(theta_n) with a relative error of a few roundings even near 0: the vector to the
// light, light - p, is formed exactly as hi + lo, and its dot with the scaled normal is
// compensated (Ogita, Rump and Oishi's Dot2 with FMA). A directional light passes
// -direction as `light` and 0 as p.
HELPER realv accurate_cos(scaled_normal_t scaled, real light_x, real light_y,
                                 real light_z, vec3v p, realv distance) {
  const vec3v normal = scaled.normal;
  realv lo_x, lo_y, lo_z;
  vec3v hi = {two_sum((realv)light_x, -p.x, &lo_x), two_sum((realv)light_y, -p.y, &lo_y),
              two_sum((realv)light_z, -p.z, &lo_z)};
  realv product_y = normal.y * hi.y, product_z = normal.z * hi.z;
  realv sum = normal.x * hi.x;
  realv error = fma(normal.x, hi.x, -sum);
  realv sum_error;
  sum = two_sum(sum, product_y, &sum_error);
  error += sum_error + fma(normal.y, hi.y, -product_y);
  sum = two_sum(sum, product_z, &sum_error);
  error += sum_error + fma(normal.z, hi.z, -product_z);
  error += dot3(normal, (vec3v){lo_x, lo_y, lo_z});
  return (sum + error) * scaled.inverse_length / distance;
}

#ifndef REAL_DOUBLE
#define AS_INTV CAT(as_int, WIDTH)
#define AS_REALV CAT(as_float, WIDTH)

// x = m 2^e with m in [0.75, 1.5), for x > 0 (a subnormal x gives e below -126). On
// AVX-512, getmant and getexp give m and e in three instructions instead of eight.
HELPER realv split_mantissa(realv x, realv* e) {
#if defined(__AVX512F__) && WIDTH == 16
  // Interval [0.75, 1.5) (3), sign of the source (0): imm 0b0011.
  realv m = __builtin_ia32_getmantps512_mask(x, 3, (realv)0, (ushort)0xffff, 4);
  // x = m' 2^getexp(x) with m' in [1, 2), and m is m' or m' / 2: e = getexp(x) - getexp(m).
  *e = __builtin_ia32_getexpps512_mask(x, (realv)0, (ushort)0xffff, 4) -
       __builtin_ia32_getexpps512_mask(m, (realv)0, (ushort)0xffff, 4);
#else
  intv bits = AS_INTV(x);
  intv exponent = (bits >> 23) - 127;
  realv m = AS_REALV((bits & 0x007fffff) | 0x3f800000);
  intv high = m >= 1.5f;  // -1 where true
  m = select(m, m * 0.5f, high);
  exponent -= high;
  *e = CAT(convert_, REALV)(exponent);
#endif
  return m;
}
#endif

#ifndef REAL_DOUBLE
// Fast mode's lobe, and both modes' limits before the light loop (PoCL's log2 and exp2 are
// out-of-line calls there, a large share of a pixel's work where it has few lights).
//
// log2(x) for x > 0: x = m 2^e (split_mantissa) and log2(m) = t P(t), t = m - 1, P a
// degree-6 fit with relative error below 1.2e-6. Subnormal x gives a value below -126,
// which the lobe turns into 0 as it should; 0 gives -127.
HELPER realv fast_log2(realv x) {
  realv e;
  realv m = split_mantissa(x, &e);
  realv t = m - 1;
  realv p = fma(fma(fma(fma(fma(fma(0.11998387f, t, -0.24276374f), t, 0.2982907f), t,
                                -0.36154732f), t, 0.4806241f), t, -0.72132826f), t,
                1.4426963f);
  return fma(t, p, e);
}

// 2^y for y <= 0: y = i + f with f in [-0.5, 0.5], 2^f by a degree-4 fit (relative error
// below 4e-6), 2^i from the exponent bits; 0 below 2^-125 (see specular_lobe). The
// integer i comes from adding 1.5 * 2^23, which rounds to the nearest integer as rint
// does, in one addition where PoCL's rint is a dozen instructions.
HELPER realv fast_exp2(realv y) {
  const real round_shift = 0x1.8p23f;
  realv clamped = fmax(y, -125.0f);
  realv shifted = clamped + round_shift;  // i in the low mantissa bits
  realv f = clamped - (shifted - round_shift);
  realv p = fma(fma(fma(fma(0.009676037f, f, 0.055922035f), f, 0.24022107f), f, 0.693121f), f,
                1.0000001f);
  realv scale = AS_REALV((AS_INTV(shifted) - AS_INTV((realv)round_shift) + 127) << 23);
  return select(p * scale, (realv)0, y < -125.0f);
}
#endif

// A lobe value below LOBE_FLOOR * min_c(ka_c / ks_c) is not evaluated: every skipped
// term ks I_m lobe is then below LOBE_FLOOR * ka I_m, so all of them together stay below
// LOBE_FLOOR times the ambient part ka sum(I_m), a lower bound of the pixel (the shares:
// accuracy.h). The reference evaluates every lobe.
#if defined(REAL_DOUBLE)
#define LOBE_FLOOR 0
#elif defined(FAST)
#define LOBE_FLOOR PHONGCL_FAST_LOBE_FLOOR
#else
#define LOBE_FLOOR PHONGCL_PRECISE_LOBE_FLOOR
#endif

// Precise mode recomputes s = 1 - cos(theta_r) exactly enough where the float lobe could
// break its bound (see the light loop): in double on devices with cl_khr_fp64, in
// float-float elsewhere, so the bound holds on every device.
#if !defined(FAST) && !defined(REAL_DOUBLE)
#define LOBE_RESCUE
#endif

// Without a colour pass on ka or ks, what skipping lobes needs of a material (its lobe's
// cosine limit, largest share and whether the rescue can be needed) is the same at every
// pixel: the host computes it once per material (host/shading/context.cpp,
// lobe_limits_of) into the material table. With such a pass, each pixel computes it from
// its own ka and ks.
#if !defined(NO_SPECULAR) && !defined(AMBIENT_PASS) && !defined(SPECULAR_PASS)
#define MATERIAL_LOBE_LIMITS
#endif

#ifndef REAL_DOUBLE
// Float-float (the lobe's rescue without fp64, the spot cone's rescue): a value hi + lo with |lo| at most half an ulp of hi, about 44 bits. Sums
// and products by Knuth's TwoSum and FMA, without full renormalization: s needs an
// absolute error below about 2^-30, not the last bit.
typedef struct {
  realv hi, lo;
} ffv;

HELPER ffv ff_quick(realv hi, realv lo) {
  realv sum = hi + lo;
  return (ffv){sum, lo - (sum - hi)};
}

HELPER ffv ff_add(ffv a, ffv b) {
  realv error;
  realv sum = two_sum(a.hi, b.hi, &error);
  return ff_quick(sum, error + (a.lo + b.lo));
}

HELPER ffv ff_sub(ffv a, ffv b) { return ff_add(a, (ffv){-b.hi, -b.lo}); }

HELPER ffv ff_mul(ffv a, ffv b) {
  realv product = a.hi * b.hi;
  realv error = fma(a.hi, b.hi, -product);
  return ff_quick(product, fma(a.hi, b.lo, fma(a.lo, b.hi, error)));
}

// (x, y, z) / |(x, y, z)|, after an exact scaling by a power of two that brings the
// largest component into [1, 2) (no overflow or underflow for any finite vector), with
// 1/sqrt refined by one Newton step in float-float.
HELPER void ff_normalize(ffv* x, ffv* y, ffv* z) {
  // A subnormal vector times 2^64 first (exact): ldexp(1, e) would overflow.
  realv up = select((realv)1, (realv)0x1p+64,
                    fmax(fabs(x->hi), fmax(fabs(y->hi), fabs(z->hi))) < (realv)REAL_MIN);
  *x = (ffv){x->hi * up, x->lo * up};
  *y = (ffv){y->hi * up, y->lo * up};
  *z = (ffv){z->hi * up, z->lo * up};
  realv scale = ldexp((realv)1, -ilogb(fmax(fabs(x->hi), fmax(fabs(y->hi), fabs(z->hi)))));
  *x = (ffv){x->hi * scale, x->lo * scale};
  *y = (ffv){y->hi * scale, y->lo * scale};
  *z = (ffv){z->hi * scale, z->lo * scale};
  ffv squared = ff_add(ff_add(ff_mul(*x, *x), ff_mul(*y, *y)), ff_mul(*z, *z));
  realv estimate = rsqrt(squared.hi);
  ffv estimate_squared = ff_mul((ffv){estimate, 0}, (ffv){estimate, 0});
  ffv product = ff_mul(squared, estimate_squared);  // about 1
  realv correction = ((realv)1 - product.hi) - product.lo;
  ffv inverse = ff_quick(estimate, (realv)0.5 * estimate * correction);
  *x = ff_mul(*x, inverse);
  *y = ff_mul(*y, inverse);
  *z = ff_mul(*z, inverse);
}

#endif

#if defined(LOBE_RESCUE) && defined(RESCUE_IN_DOUBLE)
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#define DOUBLEV CAT(double, WIDTH)
#define TO_DOUBLEV CAT(convert_double, WIDTH)

// s = 1 - cos(theta_r) from the float inputs in double precision. In float, the unit
// vectors' roundings leave s off by a few 1e-8, which alpha amplifies into more than the
// precise bound where the lobe is most of a pixel (a material without ambient and
// diffuse). Only lanes whose float lobe could be that far off come here.
HELPER realv lobe_s_exact(vec3v p, vec3v light_origin, vec3v raw_normal, real light_x,
                                 real light_y, real light_z, float observer_x,
                                 float observer_y, float observer_z) {
  DOUBLEV px = TO_DOUBLEV(p.x), py = TO_DOUBLEV(p.y), pz = TO_DOUBLEV(p.z);
  DOUBLEV nx = TO_DOUBLEV(raw_normal.x), ny = TO_DOUBLEV(raw_normal.y),
          nz = TO_DOUBLEV(raw_normal.z);
  DOUBLEV lx = (double)light_x - TO_DOUBLEV(light_origin.x),
          ly = (double)light_y - TO_DOUBLEV(light_origin.y),
          lz = (double)light_z - TO_DOUBLEV(light_origin.z);
  DOUBLEV vx = (double)observer_x - px, vy = (double)observer_y - py, vz = (double)observer_z - pz;
  // Float inputs: squares cannot overflow or underflow a double.
  DOUBLEV n_scale = rsqrt(nx * nx + ny * ny + nz * nz);
  DOUBLEV l_scale = rsqrt(lx * lx + ly * ly + lz * lz);
  DOUBLEV v_scale = rsqrt(vx * vx + vy * vy + vz * vz);
  nx *= n_scale, ny *= n_scale, nz *= n_scale;
  lx *= l_scale, ly *= l_scale, lz *= l_scale;
  vx *= v_scale, vy *= v_scale, vz *= v_scale;
  DOUBLEV twice_cos = 2 * (nx * lx + ny * ly + nz * lz);
  DOUBLEV kx = twice_cos * nx - lx - vx, ky = twice_cos * ny - ly - vy,
          kz = twice_cos * nz - lz - vz;
  return CAT(convert_float, WIDTH)(0.5 * (kx * kx + ky * ky + kz * kz));
}
#elif defined(LOBE_RESCUE)
// s = 1 - cos(theta_r) from the float inputs in float-float, where the device has no
// double precision (see the double version above for why and where).
HELPER realv lobe_s_exact(vec3v p, vec3v light_origin, vec3v raw_normal, real light_x,
                                 real light_y, real light_z, float observer_x,
                                 float observer_y, float observer_z) {
  ffv n[3] = {{raw_normal.x, 0}, {raw_normal.y, 0}, {raw_normal.z, 0}};
  ffv l[3], v[3];
  const real light[3] = {light_x, light_y, light_z};
  const real observer[3] = {observer_x, observer_y, observer_z};
  const realv position[3] = {p.x, p.y, p.z};
  const realv origin[3] = {light_origin.x, light_origin.y, light_origin.z};
  for (int c = 0; c < 3; ++c) {  // differences of floats are exact as hi + lo
    l[c].hi = two_sum((realv)light[c], -origin[c], &l[c].lo);
    v[c].hi = two_sum((realv)observer[c], -position[c], &v[c].lo);
  }
  ff_normalize(&n[0], &n[1], &n[2]);
  ff_normalize(&l[0], &l[1], &l[2]);
  ff_normalize(&v[0], &v[1], &v[2]);
  ffv cos_normal = ff_add(ff_add(ff_mul(n[0], l[0]), ff_mul(n[1], l[1])), ff_mul(n[2], l[2]));
  ffv twice_cos = {2 * cos_normal.hi, 2 * cos_normal.lo};
  ffv squared = {0, 0};
  for (int c = 0; c < 3; ++c) {
    ffv k_minus_v = ff_sub(ff_sub(ff_mul(twice_cos, n[c]), l[c]), v[c]);
    squared = ff_add(squared, ff_mul(k_minus_v, k_minus_v));
  }
  return (realv)0.5 * (squared.hi + squared.lo);
}
#endif

#ifdef SPOT_LIGHTS
// The share of a pixel's error that the cone's float rounding may take before t is
// recomputed exactly (accuracy.h).
#ifdef FAST
#define CONE_BUDGET PHONGCL_FAST_CONE_BUDGET
#else
#define CONE_BUDGET PHONGCL_PRECISE_CONE_BUDGET
#endif

// A spot light's cone factor (docs/model.md): t = clamp((cd - cos outer) * scale, 0, 1),
// squared, with cd = axis . (-l). It is formed as t = ((1 - cos outer) - (1 - cd)) * scale
// with 1 - cd = |axis + l|^2 / 2, which keeps its relative accuracy near cd = 1 (narrow
// cones), and 1 - cos outer from the host as hi + lo.
typedef struct {
  real axis_x, axis_y, axis_z;  // unit
  real outer_hi, outer_lo;      // 1 - cos(outer angle) = hi + lo
  real scale;                   // 1 / max(1e-3, cos inner - cos outer)
} cone_t;

HELPER cone_t cone_of(__global const float* shape) {
  // Scaled by the largest component first, so no finite axis overflows or underflows.
  real largest = fmax(fabs((real)shape[0]), fmax(fabs((real)shape[1]), fabs((real)shape[2])));
  real ax = shape[0] / largest, ay = shape[1] / largest, az = shape[2] / largest;
  real inverse = rsqrt(ax * ax + ay * ay + az * az);
  cone_t cone = {ax * inverse, ay * inverse, az * inverse, shape[3], shape[4],
                 (real)shape[5] + (real)shape[9]};
  return cone;
}

// t before clamping, from the unit vector l towards the light, in `real`.
HELPER realv cone_t_of(cone_t cone, vec3v l) {
  vec3v sum = {(realv)cone.axis_x + l.x, (realv)cone.axis_y + l.y, (realv)cone.axis_z + l.z};
  realv one_minus_cd = (realv)0.5 * dot3(sum, sum);
  return (((realv)cone.outer_hi - one_minus_cd) + (realv)cone.outer_lo) * (realv)cone.scale;
}

#ifndef REAL_DOUBLE
// The same t from the float inputs in float-float: l = (light - p) / |light - p| and the
// axis are normalized in float-float, so 1 - cd carries an absolute error near 2^-44
// instead of float's few 1e-8, which the cone's scale (up to 1e3) would amplify.
HELPER realv cone_t_exact(__global const float* shape, real light_x, real light_y,
                                 real light_z, vec3v p) {
  ffv l[3], axis[3];
  const real light[3] = {light_x, light_y, light_z};
  const realv position[3] = {p.x, p.y, p.z};
  for (int c = 0; c < 3; ++c) {
    l[c].hi = two_sum((realv)light[c], -position[c], &l[c].lo);
    axis[c] = (ffv){(realv)shape[c], (realv)0};
  }
  ff_normalize(&l[0], &l[1], &l[2]);
  ff_normalize(&axis[0], &axis[1], &axis[2]);
  ffv squared = {0, 0};
  for (int c = 0; c < 3; ++c) {
    ffv sum = ff_add(axis[c], l[c]);
    squared = ff_add(squared, ff_mul(sum, sum));
  }
  ffv one_minus_cd = {(realv)0.5 * squared.hi, (realv)0.5 * squared.lo};
  ffv difference = ff_sub((ffv){(realv)shape[3], (realv)shape[4]}, one_minus_cd);
  return (difference.hi + difference.lo) * (realv)shape[5];
}
#endif
#endif

#ifdef SHININESS_HALVES
// x^(halves / 2) for x in (0, 1]: every material has the shininess halves / 2, a whole or
// half number, raised to by a multiplication chain (unrolled at build time) and, for an odd
// count of halves, sqrt(x) = x / sqrt(x) from inverse_sqrt (where the hardware has its
// estimate, a square root instruction takes several times longer): no more than halves / 2
// roundings and the square root's few (accuracy.h). The caller passes only x whose power is
// above 2^-125 (see chain_floor), so no product goes subnormal.
HELPER realv power_of_halves(realv x, int halves) {
  realv power = (halves & 1) ? x * inverse_sqrt(x) : (realv)1;
  realv base = x;
#pragma unroll
  for (int e = halves >> 1; e > 0; e >>= 1) {
    if (e & 1) power *= base;
    base *= base;
  }
  return power;
}
#endif

// max(cos, 0)^shininess for shininess > 0.
//
// Lobe values below about 2^-125 are flushed to 0: subnormal floats cost CPUs a
// hundred cycles or more per operation, and such a value is below 1e-37 of ks I_m.
#ifdef FAST
// From cos = cos(theta_r) in (0, 1] itself: fast mode's error budget absorbs the
// rounding of cos near 1 (see the light loop).
HELPER realv specular_lobe(realv cos_reflect, realv shininess) {
#ifdef SHININESS_HALVES
  (void)shininess;
  return power_of_halves(cos_reflect, SHININESS_HALVES);
#else
  return fast_exp2(shininess * fast_log2(cos_reflect));
#endif
}
#else
#ifdef REAL_DOUBLE
HELPER realv log_one_minus(realv s) { return log1p(-s); }
HELPER realv exp_nonpositive(realv x) { return exp(x); }
#else
// 1 / x for x in [1.75, 2.5]: the hardware estimate and one Newton step (about one ulp
// from AVX-512's, two from AVX's), which is all the caller needs, where a division takes
// several times longer.
HELPER realv reciprocal(realv x) {
#ifdef HARDWARE_ESTIMATES
  realv estimate = rcp_estimate(x);
  return estimate * fma(-x, estimate, 2.0f);
#else
  return (realv)1 / x;
#endif
}

// log(1 - s) for s in [0, 1), within a few ulps of the result also for tiny s. u = 1 - s
// is rounded, but 1 - s = u + c exactly with c = (1 - u) - s (Sterbenz: both
// subtractions are exact), and log(u + c) = log(u) + c / u to far below an ulp. With
// u = m 2^e (m in [0.75, 1.5)), log(m) = 2 atanh(f), f = (m - 1) / (m + 1) in
// [-1/7, 1/5], whose odd series in f is cut after f^13 (truncation below 3e-10).
HELPER realv log_one_minus(realv s) {
  const real ln2_hi = 0x1.62e4p-1f, ln2_lo = 0x1.7f7d1cp-20f;  // ln 2 = hi + lo, hi e exact
  realv u = 1 - s;
  realv c = ((realv)1 - u) - s;
  realv e;
  realv m = split_mantissa(u, &e);
  realv f = (m - 1) * reciprocal(m + 1);
  realv z = f * f;
  realv series =
      fma(fma(fma(fma(fma(fma(0x1.3b13b2p-3f, z, 0x1.745d18p-3f), z, 0x1.c71c72p-3f), z,
                      0x1.24924ap-2f), z, 0x1.99999ap-2f), z, 0x1.555556p-1f), z, 2.0f);
  // c / u with u in [0.5, 1] where c != 0 (else c is 0): c (2 - u) is off by (1 - u)^2 of c.
  realv small_terms = fma(e, ln2_lo, fma(c, (realv)2 - u, f * series));
  return fma(e, ln2_hi, small_terms);
}

// e^x for x in [-87, 0]: x = n ln 2 + r with |r| <= ln 2 / 2 (Cody and Waite), e^r by its
// Taylor polynomial of degree 7 (truncation below 6e-9), 2^n from the exponent bits.
// Adding 1.5 * 2^23 rounds x / ln 2 to the nearest integer in one addition.
HELPER realv exp_nonpositive(realv x) {
  const real ln2_hi = 0x1.62e4p-1f, ln2_lo = 0x1.7f7d1cp-20f;
  const real round_shift = 0x1.8p23f;
  realv shifted = fma(x, (realv)0x1.715476p+0f, (realv)round_shift);  // n in the low bits
  realv n = shifted - round_shift;
  realv r = fma(-n, (realv)ln2_lo, fma(-n, (realv)ln2_hi, x));
  realv p = fma(fma(fma(fma(fma(fma(fma(0x1.a01a02p-13f, r, 0x1.6c16c2p-10f), r,
                                        0x1.111112p-7f), r, 0x1.555556p-5f), r,
                                0x1.555556p-3f), r, 0.5f), r, 1.0f), r, 1.0f);
  realv scale = AS_REALV((AS_INTV(shifted) - AS_INTV((realv)round_shift) + 127) << 23);
  return p * scale;
}
#endif

// From s = 1 - cos >= 0, s < 1: computing s = |l - r|^2 / 2 (specular_of) keeps cos^alpha
// accurate near cos = 1 at high shininess, where 1 - cos rounded in float would be off by
// alpha ulps.
HELPER realv specular_lobe(realv s, realv shininess) {
#ifdef SHININESS_HALVES
  // 1 - s = u + c exactly (see log_one_minus), and (u + c)^alpha = u^(alpha - 1) (u + alpha
  // c) to far below an ulp, c being below half an ulp of u.
  realv u = 1 - s;
  realv c = ((realv)1 - u) - s;
  return power_of_halves(u, SHININESS_HALVES - 2) * fma(shininess, c, u);
#else
  const real smallest_exponent = -86;  // e^-86 is about 4.5e-38
  realv exponent = shininess * log_one_minus(s);
  realv lobe = exp_nonpositive(fmax(exponent, smallest_exponent));
  return select(lobe, (realv)0, exponent < smallest_exponent);
#endif
}
#endif

// Whether the light loop forms the unit vector l towards the light: precise's s needs it,
// and spot cones.
#if !(defined(NO_SPECULAR) || defined(FAST)) || defined(SPOT_LIGHTS)
#define FORMS_L
#endif

// What the light loop reads of a vector of pixels, set once before it.
typedef struct {
  vec3v p, n;           // positions and unit normals (harmless on background lanes)
  vec3v mirrored_view;  // the view direction mirrored about the normal (see shade)
  realv ka[3], kd[3], ks[3], shininess;
  maskv lambertian_lobe;  // lanes whose lobe is 1 wherever lit (shininess 0)
  realv lobe_limit;       // a lobe counts above this cos(theta_r) (fast), below this s (precise)
#ifdef SHININESS_HALVES
  realv chain_floor;  // the chain's argument is kept above this (no subnormal on the way)
#endif
#ifdef LOBE_RESCUE
  realv specular_over_ambient;  // max_c ks_c / (ka_c sum I_c)
  bool may_need_rescue;         // some light's lobe may need s again in double
#endif
  // What the rare paths read again: the G-buffer's normal, and the observer.
  size_t group;
  maskv geometry;
  __global const float* normal_x;
  __global const float* normal_y;
  __global const float* normal_z;
  float observer_x, observer_y, observer_z;
} pixels_t;

// One light as the light loop sees it.
typedef struct {
  real x, y, z;  // its position; a directional light's -direction
  vec3v origin;  // where the vector to it starts: the pixels, or 0 for a directional light
  real intensity[3];
  real range;
  int flags;
} light_t;

// light_of and towards_light fill their struct through a pointer: returning it by value,
// their first version left an llvm.experimental.noalias.scope.decl in the kernel, which
// Oclgrind cannot execute (scripts/oclgrind.sh).
HELPER void light_of(__global const float* data, const pixels_t* pixels, light_t* light) {
  *light = (light_t){data[0], data[1], data[2], pixels->p, {data[3], data[4], data[5]}, data[6],
                     (int)data[7]};
#ifdef DIRECTIONAL_LIGHTS
  // A directional light is a light at -direction seen from the origin: l is
  // -direction / |direction| at every pixel, and the distance is |direction|.
  if (light->flags & PHONGCL_LIGHT_DIRECTIONAL) {
    light->x = -light->x, light->y = -light->y, light->z = -light->z;
    light->origin = (vec3v){(realv)0, (realv)0, (realv)0};
  }
#endif
}

// The unit vector l towards a light and what the loop takes of it.
typedef struct {
  realv distance;
  realv cos_normal;  // cos(theta_n) = n . l
#ifdef FAST
  realv cos_reflect;  // cos(theta_r) = l . r
#endif
#ifdef FORMS_L
  vec3v l;
#endif
} towards_light_t;

// l = (r_m - p) / |r_m - p| from 1/|r_m - p|. Fast and the diffuse-only kernel need only
// its dot products (cos(theta_n), and fast's cos(theta_r) = l . r), formed straight from
// r_m - p; l itself only where it is needed.
HELPER void towards_light(const pixels_t* pixels, const light_t* light,
                          towards_light_t* result) {
  const vec3v n = pixels->n;
  const vec3v to_light = {(realv)light->x - light->origin.x, (realv)light->y - light->origin.y,
                          (realv)light->z - light->origin.z};
  towards_light_t towards;
  realv squared = dot3(to_light, to_light);
  realv inverse = inverse_sqrt(squared);
  towards.distance = squared * inverse;
#ifdef FORMS_L
  towards.l = (vec3v){to_light.x * inverse, to_light.y * inverse, to_light.z * inverse};
#endif
#if defined(NO_SPECULAR) || defined(FAST)
  towards.cos_normal = dot3(n, to_light) * inverse;
#else
  towards.cos_normal = dot3(n, towards.l);
#endif
#ifdef FAST
  towards.cos_reflect = dot3(to_light, pixels->mirrored_view) * inverse;
#endif
  // Two rare cases share one branch: squared lengths outside the safe range (rescaled as
  // normalize_with_length does) and small cosines (accurate_cos).
  maskv safe = squared > SAFE_SQUARED_MIN & squared < SAFE_SQUARED_MAX;
#ifdef REAL_DOUBLE
  maskv rare = !safe;
#else
  maskv rare = !safe | (fabs(towards.cos_normal) < ACCURATE_COS_BELOW);
#endif
  if (any_lane(rare)) {
    if (!all_lanes(safe)) {
      realv rescaled_distance;
      vec3v rescaled = normalize_with_length(to_light, &rescaled_distance);
      towards.distance = select(rescaled_distance, towards.distance, safe);
      towards.cos_normal = select(dot3(n, rescaled), towards.cos_normal, safe);
#ifdef FAST
      towards.cos_reflect = select(dot3(rescaled, pixels->mirrored_view), towards.cos_reflect, safe);
#endif
#ifdef FORMS_L
      towards.l.x = select(rescaled.x, towards.l.x, safe);
      towards.l.y = select(rescaled.y, towards.l.y, safe);
      towards.l.z = select(rescaled.z, towards.l.z, safe);
#endif
    }
#ifndef REAL_DOUBLE
    maskv small_cos = fabs(towards.cos_normal) < ACCURATE_COS_BELOW;
    if (any_lane(small_cos)) {
      const vec3v raw_normal = raw_normal_of(pixels->group, pixels->geometry, pixels->normal_x,
                                             pixels->normal_y, pixels->normal_z);
      towards.cos_normal =
          select(towards.cos_normal,
                 accurate_cos(scaled_normal_of(raw_normal), light->x, light->y, light->z,
                              light->origin, towards.distance),
                 small_cos);
    }
#endif
  }
  *result = towards;
}

#ifndef NO_SPECULAR
// The lobe max(cos(theta_r), 0)^alpha where it counts (lit lanes inside the lobe limit),
// else 0; 1 on lit lanes of a Lambertian lobe.
HELPER realv specular_of(const pixels_t* pixels, const light_t* light,
                         const towards_light_t* towards, maskv lit) {
  const realv shininess = pixels->shininess;
#ifdef FAST
  // Its rounding, amplified by alpha <= 1000, stays near 3e-4 of the lobe.
  const realv lobe_argument = towards->cos_reflect;
  const maskv in_lobe = lit & lobe_argument > pixels->lobe_limit;
  const realv outside_lobe = 1;  // cos 1: a lobe of 1, no subnormal on the way
#ifdef SHININESS_HALVES
  const realv chain_argument = fmax(lobe_argument, pixels->chain_floor);
#endif
#else
  // s = |l - r|^2 / 2 (see shade): the difference keeps s accurate near 0.
  const vec3v l_minus_r = {towards->l.x - pixels->mirrored_view.x,
                           towards->l.y - pixels->mirrored_view.y,
                           towards->l.z - pixels->mirrored_view.z};
  const realv s = (realv)0.5 * dot3(l_minus_r, l_minus_r);
  const realv lobe_argument = s;
  const maskv in_lobe = lit & s < pixels->lobe_limit;
  const realv outside_lobe = 0;  // s 0: a lobe of 1, no subnormal on the way
#ifdef SHININESS_HALVES
  const realv chain_argument = fmin(lobe_argument, (realv)1 - pixels->chain_floor);
#endif
#endif
#ifdef SHININESS_HALVES
  // The shininess is n >= 1: no lane has a Lambertian lobe, and the chain is cheap enough to
  // run without a branch, on every lane, its argument clamped to where it stays clear of
  // subnormals (the same in the lobe); lanes outside the lobe are dropped below.
  realv lobe = specular_lobe(chain_argument, shininess);
  const realv specular = 0;
#else
  const realv specular = select((realv)0, (realv)1, lit & pixels->lambertian_lobe);
  if (!any_lane(in_lobe)) return specular;
  // Lanes outside the lobe get a harmless argument.
  realv lobe = specular_lobe(select(outside_lobe, lobe_argument, in_lobe), shininess);
#endif
#ifdef LOBE_RESCUE
  // The float lobe's error is about alpha 3e-8 sqrt(s) / (1 - s) of itself; where that times
  // its share of the pixel (bounded by ks lobe I_m / (ka sum I)) could pass
  // PHONGCL_PRECISE_LOBE_BUDGET, s is recomputed in double. Compared squared: no square root
  // of s in the light loop (both sides are >= 0). Skipped where the bound before the loop
  // rules it out for every light.
  if (pixels->may_need_rescue) {
    const real light_peak = fmax(light->intensity[0], fmax(light->intensity[1], light->intensity[2]));
    realv error_scale =
        shininess * (realv)3e-8f * lobe * light_peak * pixels->specular_over_ambient;
    realv error_budget = (realv)PHONGCL_PRECISE_LOBE_BUDGET * ((realv)1 - s);
    maskv needs_double = in_lobe & (error_scale * error_scale * s > error_budget * error_budget);
    if (any_lane(needs_double)) {
      realv exact_s = lobe_s_exact(
          pixels->p, light->origin,
          raw_normal_of(pixels->group, pixels->geometry, pixels->normal_x, pixels->normal_y,
                        pixels->normal_z),
          light->x, light->y, light->z, pixels->observer_x, pixels->observer_y,
          pixels->observer_z);
      lobe = select(lobe, specular_lobe(select(outside_lobe, exact_s, in_lobe), shininess),
                    needs_double);
    }
  }
#endif
  return select(specular, lobe, in_lobe);
}
#endif

#if defined(SPOT_LIGHTS) || defined(ATTENUATION)
// What attenuation a and the spot cone's s (docs/model.md) multiply both terms by, for a
// light that has either.
HELPER realv shape_factor(const pixels_t* pixels, const light_t* light,
                          const towards_light_t* towards, maskv lit, realv diffuse,
                          realv specular, __global const float* shape,
                          __global const real* ambient_intensity) {
  realv factor = 1;
#ifdef ATTENUATION
  if (light->flags & PHONGCL_LIGHT_ATTENUATED) {  // 1 / (c + l d + q d^2)
    factor = (realv)1 / fma(fma((realv)shape[8], towards->distance, (realv)shape[7]),
                            towards->distance, (realv)shape[6]);
  }
#endif
#ifdef SPOT_LIGHTS
  if (light->flags & PHONGCL_LIGHT_SPOT) {
    const cone_t cone = cone_of(shape);
    realv t = cone_t_of(cone, towards->l);
#ifndef REAL_DOUBLE
    // In float, 1 - cd is off by up to about 5e-7 |axis + l| + 3e-7 (1 - cd), and t by scale
    // times that: a relative error 2 dt / t of s. Where that, times the light's share of the
    // pixel (its direct part over the pixel's ambient part, a lower bound of the pixel),
    // could pass CONE_BUDGET, t is recomputed in float-float (cone_t_exact).
    realv one_minus_cd = ((realv)cone.outer_hi + (realv)cone.outer_lo) - t / (realv)cone.scale;
    realv dt = (realv)cone.scale * fma((realv)5e-7f, sqrt(fmax((realv)2 * one_minus_cd, (realv)0)),
                                       (realv)3e-7f * fabs(one_minus_cd));
    maskv in_band = lit & (t > -dt) & (t < (realv)1);
    if (any_lane(in_band)) {
      realv share = 0;
      for (int c = 0; c < 3; ++c) {
        realv direct = fma(pixels->kd[c], diffuse, pixels->ks[c] * specular) * factor *
                       (realv)light->intensity[c];
        share = fmax(share, direct / (pixels->ka[c] * ambient_intensity[c]));
      }
      maskv needs_exact = in_band & ((realv)2 * dt * share > (realv)CONE_BUDGET * t);
      if (any_lane(needs_exact)) {
        t = select(t, cone_t_exact(shape, light->x, light->y, light->z, pixels->p), needs_exact);
      }
    }
#endif
    t = clamp(t, (realv)0, (realv)1);
    factor *= t * t;
  }
#endif
  return factor;
}
#endif

// A ranged light's falloff w^2 at distance d: w = clamp(1 - (d / range)^4, 0, 1).
HELPER realv range_weight(realv distance, real range) {
  realv q = distance / range;
  realv q2 = q * q;
  realv falloff = clamp((realv)1 - q2 * q2, (realv)0, (realv)1);
  return falloff * falloff;
}

__kernel void shade(__global const float* restrict position_x,
                    __global const float* restrict position_y,
                    __global const float* restrict position_z,
                    __global const float* restrict normal_x,
                    __global const float* restrict normal_y,
                    __global const float* restrict normal_z,
                    __global const int* restrict material_index,
                    __global const float* restrict ambient_pass_r,  // colour passes (or
                    __global const float* restrict ambient_pass_g,  // unused): factors of
                    __global const float* restrict ambient_pass_b,  // ka, kd and ks per
                    __global const float* restrict diffuse_pass_r,  // pixel
                    __global const float* restrict diffuse_pass_g,
                    __global const float* restrict diffuse_pass_b,
                    __global const float* restrict specular_pass_r,
                    __global const float* restrict specular_pass_g,
                    __global const float* restrict specular_pass_b,
                    __global const float* restrict lights,
                    __global const float* restrict light_shapes,  // spot and attenuation
                    __global const int* restrict tile_light_offsets,  // tiles + 1 entries
                    __global const int* restrict tile_lights,         // light indices
                    int row_vectors, int tiles_x, int tile_shift, int tile_rows_shift,
                    __global const float* restrict materials,
                    __global const real* restrict ambient_intensity,  // sum of I_m rgb, largest I_m
                    int intensity_exponent,  // intensities arrive divided by 2^this
                    float observer_x, float observer_y, float observer_z,
                    float background_r, float background_g, float background_b,
                    __global float* restrict out, int plane_stride) {
  const size_t group = get_global_id(0);
  // The host rounds the global size up to whole work-groups; the extra work-items idle.
  if (group >= (size_t)(plane_stride / WIDTH)) return;
  const int row = (int)(group / row_vectors);
  const int column = (int)(group % row_vectors) * WIDTH;
  const int tile = (row >> tile_rows_shift) * tiles_x + (column >> tile_shift);

  vec3v p = {LOAD_PLANE(position_x, group), LOAD_PLANE(position_y, group),
             LOAD_PLANE(position_z, group)};
  vec3v raw_normal = {LOAD_PLANE(normal_x, group), LOAD_PLANE(normal_y, group),
                      LOAD_PLANE(normal_z, group)};
#ifdef NO_MATERIAL_PLANE
  intv material = 0;  // the G-buffer has no material plane: every pixel has material 0
#else
  intv material = CAT(vload, WIDTH)(group, material_index);
#endif

  // Background: any non-finite component, a zero normal or a negative material.
  maskv geometry = isfinite(p.x) & isfinite(p.y) & isfinite(p.z) & isfinite(raw_normal.x) &
                   isfinite(raw_normal.y) & isfinite(raw_normal.z) &
                   (raw_normal.x != 0 | raw_normal.y != 0 | raw_normal.z != 0) &
                   TO_MASK(material >= 0);
  // A colour pass's value that is not finite or negative makes the pixel background.
#define LOAD_PASS(name, factors)                                                          \
  realv factors[3] = {LOAD_PLANE(name##_r, group), LOAD_PLANE(name##_g, group),          \
                      LOAD_PLANE(name##_b, group)};                                      \
  for (int c = 0; c < 3; ++c) {                                                          \
    geometry &= isfinite(factors[c]) & (factors[c] >= 0);                                \
  }
#ifdef AMBIENT_PASS
  LOAD_PASS(ambient_pass, ambient_factors)
#endif
#ifdef DIFFUSE_PASS
  LOAD_PASS(diffuse_pass, diffuse_factors)
#endif
#ifdef SPECULAR_PASS
  LOAD_PASS(specular_pass, specular_factors)
#endif
  realv out_r = (realv)background_r, out_g = (realv)background_g, out_b = (realv)background_b;
#ifdef WITH_AOV
  realv ambient_r = 0, ambient_g = 0, ambient_b = 0;
  realv diffuse_r = 0, diffuse_g = 0, diffuse_b = 0;
  realv specular_r = 0, specular_g = 0, specular_b = 0;
#endif

  if (any_lane(geometry)) {
    // Background lanes get harmless geometry so that they raise no NaN below.
    p.x = select((realv)0, p.x, geometry);
    p.y = select((realv)0, p.y, geometry);
    p.z = select((realv)0, p.z, geometry);
    raw_normal.x = select((realv)0, raw_normal.x, geometry);
    raw_normal.y = select((realv)0, raw_normal.y, geometry);
    raw_normal.z = select((realv)1, raw_normal.z, geometry);
    material = select((intv)0, material, CAT(convert_int, WIDTH)(geometry));

    realv unused_length;
    vec3v n = normalize_with_length(raw_normal, &unused_length);
    vec3v to_observer = {(realv)observer_x - p.x, (realv)observer_y - p.y,
                         (realv)observer_z - p.z};
    realv observer_distance;
    vec3v v = normalize_with_length(to_observer, &observer_distance);
    // The view direction mirrored about the normal, r = 2 (n . v) n - v: the light's mirror
    // direction k = 2 (n . l) n - l has k . v = l . r, so cos(theta_r) = l . r and
    // s = 1 - cos(theta_r) = |l - r|^2 / 2, with no mirror formed per light.
    const realv twice_n_dot_v = (realv)2 * dot3(n, v);
    const vec3v mirrored_view = {fma(twice_n_dot_v, n.x, -v.x), fma(twice_n_dot_v, n.y, -v.y),
                                 fma(twice_n_dot_v, n.z, -v.z)};

    // Per-lane material entries (layout.h): broadcast when every lane has the same
    // material (the usual case), else gathered lane by lane.
    realv entry[MATERIAL_ENTRIES];
    const int first_material = material.s0;
    if (all_lanes(TO_MASK(material == first_material))) {
      __global const float* m = materials + first_material * MATERIAL_STRIDE;
      for (int e = 0; e < MATERIAL_ENTRIES; ++e) entry[e] = (realv)m[e];
    } else {
      real lane_entry[MATERIAL_ENTRIES][WIDTH];
      int lane_material[WIDTH];
      CAT(vstore, WIDTH)(material, 0, lane_material);
      for (int lane = 0; lane < WIDTH; ++lane) {
        __global const float* m = materials + lane_material[lane] * MATERIAL_STRIDE;
        for (int e = 0; e < MATERIAL_ENTRIES; ++e) lane_entry[e][lane] = m[e];
      }
      for (int e = 0; e < MATERIAL_ENTRIES; ++e) entry[e] = CAT(vload, WIDTH)(0, lane_entry[e]);
    }
    realv ka[3], kd[3], ks[3];
    for (int c = 0; c < 3; ++c) {
      ka[c] = entry[PHONGCL_MATERIAL_KA + c];
      kd[c] = entry[PHONGCL_MATERIAL_KD + c];
      ks[c] = entry[PHONGCL_MATERIAL_KS + c];
    }
    const realv shininess = entry[PHONGCL_MATERIAL_SHININESS];
    for (int c = 0; c < 3; ++c) {  // background lanes keep the material's own values
#ifdef AMBIENT_PASS
      ka[c] *= select((realv)1, ambient_factors[c], geometry);
#endif
#ifdef DIFFUSE_PASS
      kd[c] *= select((realv)1, diffuse_factors[c], geometry);
#endif
#ifdef SPECULAR_PASS
      ks[c] *= select((realv)1, specular_factors[c], geometry);
#endif
    }
    maskv has_specular = ks[0] > 0 | ks[1] > 0 | ks[2] > 0;
    // Lanes whose lobe is 1 wherever lit (shininess 0), and lanes that have a lobe to
    // evaluate: combined once here to keep few masks live in the light loop.
    maskv lambertian_lobe = has_specular & (shininess == 0);
    maskv lobe_lanes = has_specular & (observer_distance > 0) & (shininess != 0);
#ifndef NO_SPECULAR
    // The lobe matters only while s < lobe_s_limit (LOBE_FLOOR): (1 - s)^alpha > floor.
    // In precise, specular_over_ambient = max_c ks_c / (ka_c sum I_c) is a lobe's largest
    // share of the pixel per unit of I_m (see lobe_s_exact).
#ifdef MATERIAL_LOBE_LIMITS
    realv lobe_cos_limit = entry[PHONGCL_MATERIAL_COS_LIMIT];
#ifdef LOBE_RESCUE
    const realv specular_over_ambient = entry[PHONGCL_MATERIAL_LOBE_SHARE];
#endif
#else
    realv ambient_over_specular = (realv)INFINITY;
#ifdef LOBE_RESCUE
    realv specular_over_ambient = 0;
#endif
    for (int c = 0; c < 3; ++c) {
      realv ka_c = ka[c], ks_c = ks[c];
      ambient_over_specular = select(ambient_over_specular, fmin(ambient_over_specular, ka_c / ks_c),
                                     ks_c > 0);
#ifdef LOBE_RESCUE
      specular_over_ambient = fmax(specular_over_ambient, ks_c / (ka_c * ambient_intensity[c]));
#endif
    }
    // cos(theta_r)^alpha > floor where cos(theta_r) > lobe_cos_limit, i.e. s < lobe_s_limit.
#ifdef REAL_DOUBLE
    realv lobe_cos_limit = exp2(log2((realv)LOBE_FLOOR * ambient_over_specular) / shininess);
#else
    // Lowered by 1e-4, more than fast_log2's and fast_exp2's error, so that no lobe above the
    // floor is skipped for it (one above 1, of a lobe that is never above the floor, is 1).
    realv lobe_cos_limit =
        (realv)(1 - 1e-4f) *
        fast_exp2(fmin(fast_log2((realv)LOBE_FLOOR * ambient_over_specular) / shininess, (realv)0));
#endif
#endif
#ifdef SHININESS_HALVES
    // Below this base the lobe is under 2^-125 (and its chain would pass through slow
    // subnormals): such lobes count as outside it.
    const realv chain_floor = exp2(-250.0f / SHININESS_HALVES);
    lobe_cos_limit = fmax(lobe_cos_limit, chain_floor);
#endif
#ifdef FAST
    lobe_cos_limit = select((realv)2, lobe_cos_limit, lobe_lanes);  // no lobe: no cos above 2
#else
    realv lobe_s_limit = select((realv)-1, (realv)1 - lobe_cos_limit, lobe_lanes);  // nor s < -1
#endif
#ifdef LOBE_RESCUE
    // The rescue's test in the light loop (see there) is alpha 3e-8 g(s) peak
    // specular_over_ambient > budget with g(s) = sqrt(s) (1 - s)^(alpha - 1), which is
    // largest at s = 1 / (2 alpha - 1) for alpha > 1, 1 at alpha = 1 (and unbounded below):
    // with the scene's brightest light for peak, twice that bound within the budget in every
    // lane means that no light's lobe here can need the rescue, and the loop skips its test.
#ifdef MATERIAL_LOBE_LIMITS
    const bool may_need_rescue =
        any_lane(lobe_lanes & (entry[PHONGCL_MATERIAL_RESCUE] != (realv)0));
#else
    realv peak_s = (realv)1 / fmax((realv)2 * shininess - 1, (realv)1);
    realv peak_g =
        select(sqrt(peak_s) * fast_exp2((shininess - 1) * fast_log2((realv)1 - peak_s)), (realv)1,
               shininess <= 1);
    peak_g = select(peak_g, (realv)INFINITY, shininess < 1);
    const bool may_need_rescue =
        any_lane(lobe_lanes & ((realv)2 * shininess * (realv)3e-8f * peak_g *
                                   (realv)ambient_intensity[3] * specular_over_ambient >
                               (realv)PHONGCL_PRECISE_LOBE_BUDGET));
#endif
#endif
#endif

    pixels_t pixels;
    pixels.p = p;
    pixels.n = n;
    pixels.mirrored_view = mirrored_view;
    for (int c = 0; c < 3; ++c) {
      pixels.ka[c] = ka[c];
      pixels.kd[c] = kd[c];
      pixels.ks[c] = ks[c];
    }
    pixels.shininess = shininess;
    pixels.lambertian_lobe = lambertian_lobe;
#ifndef NO_SPECULAR
#ifdef FAST
    pixels.lobe_limit = lobe_cos_limit;
#else
    pixels.lobe_limit = lobe_s_limit;
#endif
#ifdef SHININESS_HALVES
    pixels.chain_floor = chain_floor;
#endif
#ifdef LOBE_RESCUE
    pixels.specular_over_ambient = specular_over_ambient;
    pixels.may_need_rescue = may_need_rescue;
#endif
#endif
    pixels.group = group;
    pixels.geometry = geometry;
    pixels.normal_x = normal_x;
    pixels.normal_y = normal_y;
    pixels.normal_z = normal_z;
    pixels.observer_x = observer_x;
    pixels.observer_y = observer_y;
    pixels.observer_z = observer_z;

    // Sums over lights of I_m * diffuse_m and I_m * specular_m, summed in blocks of
    // LIGHT_BLOCK lights so that the rounding error grows with the block length and
    // the block count, not with the light count.
    realv diffuse_sum_r = 0, diffuse_sum_g = 0, diffuse_sum_b = 0;
    realv specular_sum_r = 0, specular_sum_g = 0, specular_sum_b = 0;
    //
    // A block is the lights of one range of LIGHT_BLOCK light indices (tile lists are in
    // light order), not LIGHT_BLOCK consecutive entries of the list: a light culled from a
    // tile would have added exactly 0 there, so every block sums the same terms whichever
    // lights culling dropped, and an image is bit-identical however it is culled or cut
    // into bands.
    const int tile_end = tile_light_offsets[tile + 1];
    for (int entry = tile_light_offsets[tile]; entry < tile_end;) {
      const int block = tile_lights[entry] / LIGHT_BLOCK;
      realv block_diffuse_r = 0, block_diffuse_g = 0, block_diffuse_b = 0;
      realv block_specular_r = 0, block_specular_g = 0, block_specular_b = 0;
      for (; entry < tile_end && tile_lights[entry] / LIGHT_BLOCK == block; ++entry) {
        const int light_index = tile_lights[entry];
        light_t light;
        light_of(lights + light_index * LIGHT_STRIDE, &pixels, &light);
        towards_light_t towards;
        towards_light(&pixels, &light, &towards);
        // A light at the pixel itself (distance 0) has a NaN direction: not lit either.
        const maskv lit = towards.cos_normal > 0;
#if !defined(NO_SPECULAR) && !defined(SHININESS_HALVES)
        // Worth a branch only when it saves an expensive lobe: a data-dependent branch
        // the CPU mispredicts costs about as much as a cheap lobe.
        if (!any_lane(lit)) continue;
#endif
        realv diffuse = select((realv)0, towards.cos_normal, lit);
#ifdef NO_SPECULAR
        realv specular = 0;
#else
        realv specular = specular_of(&pixels, &light, &towards, lit);
#endif
#if defined(SPOT_LIGHTS) || defined(ATTENUATION)
        // Attenuation and the spot cone (docs/model.md) scale both terms; other lights skip
        // them.
        if (light.flags & (PHONGCL_LIGHT_SPOT | PHONGCL_LIGHT_ATTENUATED)) {
          const realv factor =
              shape_factor(&pixels, &light, &towards, lit, diffuse, specular,
                           light_shapes + light_index * SHAPE_STRIDE, ambient_intensity);
          diffuse *= factor;
          specular *= factor;
        }
#endif
        // A ranged light's falloff w^2 (docs/model.md) scales both terms; unranged lights,
        // the common case, skip the multiplications.
        if (light.range > 0) {
          const realv weight = range_weight(towards.distance, light.range);
          diffuse *= weight;
          specular *= weight;
        }

        block_diffuse_r = fma(diffuse, (realv)light.intensity[0], block_diffuse_r);
        block_diffuse_g = fma(diffuse, (realv)light.intensity[1], block_diffuse_g);
        block_diffuse_b = fma(diffuse, (realv)light.intensity[2], block_diffuse_b);
#ifndef NO_SPECULAR
        block_specular_r = fma(specular, (realv)light.intensity[0], block_specular_r);
        block_specular_g = fma(specular, (realv)light.intensity[1], block_specular_g);
        block_specular_b = fma(specular, (realv)light.intensity[2], block_specular_b);
#endif
      }
      diffuse_sum_r += block_diffuse_r;
      diffuse_sum_g += block_diffuse_g;
      diffuse_sum_b += block_diffuse_b;
      specular_sum_r += block_specular_r;
      specular_sum_g += block_specular_g;
      specular_sum_b += block_specular_b;
    }

    realv ambient_part_r = ka[0] * ambient_intensity[0];
    realv ambient_part_g = ka[1] * ambient_intensity[1];
    realv ambient_part_b = ka[2] * ambient_intensity[2];
    realv diffuse_part_r = kd[0] * diffuse_sum_r;
    realv diffuse_part_g = kd[1] * diffuse_sum_g;
    realv diffuse_part_b = kd[2] * diffuse_sum_b;
    realv specular_part_r = ks[0] * specular_sum_r;
    realv specular_part_g = ks[1] * specular_sum_g;
    realv specular_part_b = ks[2] * specular_sum_b;

    out_r = select(out_r, ldexp(ambient_part_r + diffuse_part_r + specular_part_r, intensity_exponent), geometry);
    out_g = select(out_g, ldexp(ambient_part_g + diffuse_part_g + specular_part_g, intensity_exponent), geometry);
    out_b = select(out_b, ldexp(ambient_part_b + diffuse_part_b + specular_part_b, intensity_exponent), geometry);
#ifdef WITH_AOV
    ambient_r = select((realv)0, ldexp(ambient_part_r, intensity_exponent), geometry);
    ambient_g = select((realv)0, ldexp(ambient_part_g, intensity_exponent), geometry);
    ambient_b = select((realv)0, ldexp(ambient_part_b, intensity_exponent), geometry);
    diffuse_r = select((realv)0, ldexp(diffuse_part_r, intensity_exponent), geometry);
    diffuse_g = select((realv)0, ldexp(diffuse_part_g, intensity_exponent), geometry);
    diffuse_b = select((realv)0, ldexp(diffuse_part_b, intensity_exponent), geometry);
    specular_r = select((realv)0, ldexp(specular_part_r, intensity_exponent), geometry);
    specular_g = select((realv)0, ldexp(specular_part_g, intensity_exponent), geometry);
    specular_b = select((realv)0, ldexp(specular_part_b, intensity_exponent), geometry);
#endif
  }

  STORE_PLANE(out_r, out, group);
  STORE_PLANE(out_g, out + plane_stride, group);
  STORE_PLANE(out_b, out + 2 * plane_stride, group);
#ifdef WITH_AOV
  STORE_PLANE(ambient_r, out + 3 * plane_stride, group);
  STORE_PLANE(ambient_g, out + 4 * plane_stride, group);
  STORE_PLANE(ambient_b, out + 5 * plane_stride, group);
  STORE_PLANE(diffuse_r, out + 6 * plane_stride, group);
  STORE_PLANE(diffuse_g, out + 7 * plane_stride, group);
  STORE_PLANE(diffuse_b, out + 8 * plane_stride, group);
  STORE_PLANE(specular_r, out + 9 * plane_stride, group);
  STORE_PLANE(specular_g, out + 10 * plane_stride, group);
  STORE_PLANE(specular_b, out + 11 * plane_stride, group);
#endif
}
