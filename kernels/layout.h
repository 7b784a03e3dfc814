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
// Per material, in floats: ka rgb, kd rgb, ks rgb, shininess, then what skipping its
// lobes needs where no colour pass changes ka or ks (host/shading/context.cpp,
// lobe_limits_of): the cosine below which its lobe is under the mode's floor, its largest
// lobe share max_c ks_c / (ka_c sum I_c) (precise), 1 where the lobe rescue may be needed
// (precise); unused x3. The kernel reads the first PHONGCL_MATERIAL_ENTRIES.
#define PHONGCL_MATERIAL_STRIDE 16
#define PHONGCL_MATERIAL_ENTRIES 13
#define PHONGCL_MATERIAL_KA 0
#define PHONGCL_MATERIAL_KD 3
#define PHONGCL_MATERIAL_KS 6
#define PHONGCL_MATERIAL_SHININESS 9
#define PHONGCL_MATERIAL_COS_LIMIT 10
#define PHONGCL_MATERIAL_LOBE_SHARE 11
#define PHONGCL_MATERIAL_RESCUE 12
// Lights per partial sum: keeps float accumulation error near sqrt(block) + sqrt(blocks)
// roundings for 65,536 lights.
#define PHONGCL_LIGHT_BLOCK 256

#endif
