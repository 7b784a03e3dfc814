// Shades tiny inputs with kernel variants (modes reference, precise, fast, each with and
// without AOVs, each on scenes with and without specular, with a chained shininess, and
// with every light type, attenuation and colour passes):
// all modes by default, or the one named by the arguments ("precise aov").
// Run under Oclgrind by scripts/oclgrind.sh, whose memory and data-race checks then cover
// every kernel the library builds. Exits 1 if an output value is not finite.
#include <cstdio>
#include <cstring>
#include <phongcl/phongcl.hpp>

int main(int argc, char** argv) {
  using namespace phongcl;
  try {
    std::vector<ShadeOptions> variants;
    if (argc > 1) {
      ShadeOptions options;
      options.mode = parse_mode(argv[1]);
      options.aov = argc > 2 && std::strcmp(argv[2], "aov") == 0;
      variants.push_back(options);
    } else {
      for (Mode mode : {Mode::reference, Mode::precise, Mode::fast}) {
        for (bool aov : {false, true}) variants.push_back(ShadeOptions{mode, aov});
      }
    }
    // 24 x 10 and 20 x 9 pixels: neither a whole number of vectors, so the padding is used.
    const SceneAndGBuffer demo = make_demo(24, 10);  // several materials, background pixels
    SyntheticOptions synthetic_options;
    synthetic_options.width = 20;
    synthetic_options.height = 9;
    synthetic_options.light_count = 3;
    synthetic_options.light_range = 8;  // lights with a range
    const SceneAndGBuffer synthetic = make_synthetic(synthetic_options);
    // The build options that depend on the scene: no specular anywhere (-DNO_SPECULAR) and
    // one shininess for the lobe's multiplication chain (-DSHININESS_HALVES).
    SceneAndGBuffer matte = synthetic, integer_shininess = synthetic;
    for (Material& m : matte.scene.materials) m.specular = {0, 0, 0};
    for (Material& m : integer_shininess.scene.materials) m.shininess = 32;

    // Every light type at once (-DDIRECTIONAL_LIGHTS -DSPOT_LIGHTS -DATTENUATION) over
    // colour passes of every kind (-DAMBIENT_PASS -DDIFFUSE_PASS -DSPECULAR_PASS).
    SceneAndGBuffer typed = synthetic;
    typed.scene.lights[0].type = LightType::directional;
    typed.scene.lights[0].range = 0;
    typed.scene.lights[0].direction = {0.2f, -1, 0.3f};
    typed.scene.lights[1].type = LightType::spot;
    typed.scene.lights[1].direction = {0, -1, 0};
    typed.scene.lights[1].attenuation = {0.5f, 0.1f, 0.2f};
    typed.scene.lights[2].attenuation = {0, 0, 1};
    for (const char* pass : {"Emit", "DiffCol", "GlossCol"}) {
      GBuffer::ColourPass& planes = typed.gbuffer.colour_passes[pass];
      for (std::vector<float>* plane : {&planes.r, &planes.g, &planes.b}) {
        plane->assign(typed.gbuffer.pixel_count(), 0.75f);
      }
    }
    typed.scene.materials[0].ambient_pass = "Emit";
    typed.scene.materials[0].diffuse_pass = "DiffCol";
    typed.scene.materials[0].specular_pass = "GlossCol";

    const SceneAndGBuffer* const inputs[] = {&demo, &synthetic, &matte, &integer_shininess, &typed};
    Context context;
    std::printf("device: %s\n", context.device().name.c_str());
    int failures = 0;
    for (const ShadeOptions& options : variants) {
      for (const SceneAndGBuffer* input : inputs) {
        const Image image = context.shade(input->gbuffer, input->scene, options);
        const ErrorStats error = compare_images(image, image);
        failures += error.non_finite == 0 ? 0 : 1;
        std::printf("%dx%d %s%s: %zu non-finite values\n", image.width, image.height,
                    to_string(options.mode), options.aov ? " aov" : "", error.non_finite);
      }
    }
    return failures == 0 ? 0 : 1;
  } catch (const Error& e) {
    std::fprintf(stderr, "phongcl_variants: %s\n", e.what());
    return 1;
  }
}
