// What the host and the kernel share: the layouts of the light and material buffers the
// host packs (host/shading/context.cpp) and kernels/phong.cl reads, and the light block length.
// Plain #defines, valid C++ and OpenCL C alike; cmake/embed_kernels.cmake puts this file in
// place of phong.cl's #include, so the embedded source is one text.
#ifndef PHONGCL_LAYOUT_H
#define PHONGCL_LAYOUT_H

// Per light, in floats: x y z (position; a directional light's direction), r g b
// (intensity), range, flags (the PHONGCL_LIGHT_* bits below, as a float).
#define PHONGCL_LIGHT_STRIDE 8
#define PHONGCL_LIGHT_DIRECTIONAL 1
#define PHONGCL_LIGHT_SPOT 2
#define PHONGCL_LIGHT_ATTENUATED 4
// Per light, in floats, what spot lights and attenuation add: the spot's axis x y z (as
// given), 1 - cos(outer angle) as hi + lo, the cone's scale 1 / max(1e-3, cos inner -
// cos outer) as hi, attenuation c l q, the scale's lo, unused x2.
#define PHONGCL_SHAPE_STRIDE 12
// Per material, in floats: ka rgb, kd rgb, ks rgb, shininess, unused x2.
#define PHONGCL_MATERIAL_STRIDE 12
// Lights per partial sum: keeps float accumulation error near sqrt(block) + sqrt(blocks)
// roundings for 65,536 lights.
#define PHONGCL_LIGHT_BLOCK 256

#endif
