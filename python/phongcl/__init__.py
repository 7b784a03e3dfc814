"""phongcl: Phong deferred shading of G-buffers with OpenCL, from numpy arrays.

    import phongcl
    context = phongcl.Context()
    scene = phongcl.load_scene("scene.json")
    gbuffer = phongcl.load_gbuffer("gbuffer.exr", scene)
    image, channels, stats = context.shade(gbuffer, scene, mode="precise")
    phongcl.save_image(image, "out.exr")

Every problem is raised as phongcl.Error (a RuntimeError) with the library's one-line
message. See docs/python.md.
"""

from ._phongcl import (
    Context,
    DeviceGroup,
    DeviceInfo,
    Error,
    ErrorStats,
    GBuffer,
    Scene,
    ShadeResult,
    ShadeStats,
    compare_images,
    devices,
    load_gbuffer,
    load_image,
    load_scene,
    render_sequence,
    save_gbuffer,
    save_image,
    shade_to_exr,
)

__all__ = [
    "Context",
    "DeviceGroup",
    "DeviceInfo",
    "Error",
    "ErrorStats",
    "GBuffer",
    "Scene",
    "ShadeResult",
    "ShadeStats",
    "compare_images",
    "devices",
    "load_gbuffer",
    "load_image",
    "load_scene",
    "render_sequence",
    "save_gbuffer",
    "save_image",
    "shade_to_exr",
]
