// What the host and the kernel share: the layouts of the light and material buffers the
// host packs (host/shading/context.cpp) and kernels/phong.cl reads, and the light block length.
// Plain #defines, valid C++ and OpenCL C alike; cmake/embed_kernels.cmake puts this file in
// place of phong.cl's #include, so the embedded source is one text.
#ifndef PHONGCL_LAYOUT_H
#define PHONGCL_LAYOUT_H

// Per light, in floats: x y z, r g b (intensity), range, unused.
#define PHONGCL_LIGHT_STRIDE 8
// Per material, in floats: ka rgb, kd rgb, ks rgb, shininess, unused x2.
#define PHONGCL_MATERIAL_STRIDE 12
// Lights per partial sum: keeps float accumulation error near sqrt(block) + sqrt(blocks)
// roundings for 65,536 lights.
#define PHONGCL_LIGHT_BLOCK 256

#endif
