// Shade a G-buffer with a scene and save the image: the library's shortest use.
#include <phongcl/phongcl.hpp>

int main() {
  phongcl::Context context;  // PoCL's first CPU device (or PHONGCL_DEVICE)
  const phongcl::Scene scene = phongcl::load_scene("scene.json");
  // Reads positions, normals, the material index and the colour passes the scene names.
  const phongcl::GBuffer gbuffer = phongcl::load_gbuffer("gbuffer.exr", scene);
  const phongcl::Image image = context.shade(gbuffer, scene);  // Mode::precise
  phongcl::save_image(image, "out.exr");
}
