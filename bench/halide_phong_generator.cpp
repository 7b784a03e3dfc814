// Build-time generator of the Halide peer (bench/halide_baseline.hpp): defines the Phong
// model in Halide 14 and compiles it ahead of time for this machine (Target "host", or
// PHONGCL_HALIDE_TARGET), four pipelines (pow or fast_pow, one material or several) per
// schedule, one Halide runtime and halide_schedules.h (the table of them all), into
// OUTPUT_DIR. Ahead of time because Halide's JIT brings LLVM 14 into the process, whose
// symbols collide with PoCL's LLVM 15: the benchmark process holds only the generated code.
// The benchmarks try every schedule and hold phongcl against the fastest on the CPU.
//
//   halide_phong_generator OUTPUT_DIR SCHEDULE...
//   SCHEDULE: pairs | vectors16 | an autoscheduler's plugin file (libautoschedule_NAME.so)
#include <Halide.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace {

using Halide::Expr;
using Halide::Func;
using Halide::ImageParam;
using Halide::Param;
using Halide::RDom;
using Halide::Tuple;
using Halide::Var;

// One pipeline: its inputs, in the order of the generated function's arguments
// (see halide_baseline.cpp), and its output Func.
struct Pipeline {
  ImageParam position_x{Halide::Float(32), 2, "position_x"},
      position_y{Halide::Float(32), 2, "position_y"},
      position_z{Halide::Float(32), 2, "position_z"};
  ImageParam normal_x{Halide::Float(32), 2, "normal_x"}, normal_y{Halide::Float(32), 2, "normal_y"},
      normal_z{Halide::Float(32), 2, "normal_z"};
  ImageParam material_index{Halide::Int(32), 2, "material_index"};  // several materials only
  ImageParam lights{Halide::Float(32), 2, "lights"};                // (x y z r g b, lights)
  ImageParam materials{Halide::Float(32), 2, "materials"};  // (ka kd ks rgb, shininess; materials)
  Param<float> observer_x{"observer_x"}, observer_y{"observer_y"}, observer_z{"observer_z"};
  Param<float> background_r{"background_r"}, background_g{"background_g"},
      background_b{"background_b"};
  // Sum of I_m per channel.
  Param<float> ambient_intensity_r{"ambient_intensity_r"},
      ambient_intensity_g{"ambient_intensity_g"}, ambient_intensity_b{"ambient_intensity_b"};
  Func out{"out"};
  bool several_materials;

  Pipeline(bool fast, bool several, const Halide::Target& target, const std::string& schedule);
  std::vector<Halide::Argument> arguments() const;
};

Pipeline::Pipeline(bool fast, bool several, const Halide::Target& target,
                   const std::string& schedule)
    : several_materials(several) {
  Var x("x"), y("y"), c("c"), xo("xo"), xi("xi");
  auto inverse_length = [fast](Expr squared) {
    return fast ? Halide::fast_inverse_sqrt(squared) : 1.0f / Halide::sqrt(squared);
  };

  // Per pixel, outside the light loop: the unit normal, the unit vector to the observer,
  // whether the pixel has geometry and its material's coefficients.
  Expr px = position_x(x, y), py = position_y(x, y), pz = position_z(x, y);
  Expr nx = normal_x(x, y), ny = normal_y(x, y), nz = normal_z(x, y);
  Expr normal_scale = inverse_length(nx * nx + ny * ny + nz * nz);
  Expr ox = observer_x - px, oy = observer_y - py, oz = observer_z - pz;
  Expr observer_scale = inverse_length(ox * ox + oy * oy + oz * oz);
  Expr material =
      several ? Halide::clamp(material_index(x, y), 0, materials.dim(1).extent() - 1) : Expr(0);
  Expr geometry = Halide::is_finite(px) && Halide::is_finite(py) && Halide::is_finite(pz) &&
                  Halide::is_finite(nx) && Halide::is_finite(ny) && Halide::is_finite(nz) &&
                  (nx != 0 || ny != 0 || nz != 0);
  if (several) geometry = geometry && material_index(x, y) >= 0;
  Func surface("surface");
  surface(x, y) = Tuple(nx * normal_scale, ny * normal_scale, nz * normal_scale,
                        ox * observer_scale, oy * observer_scale, oz * observer_scale,
                        materials(9, material), Halide::select(geometry, 1, 0));

  // The light loop: sums of I_m diffuse_m and I_m specular_m per channel.
  RDom light(0, lights.dim(1).extent(), "light");
  Expr n_x = surface(x, y)[0], n_y = surface(x, y)[1], n_z = surface(x, y)[2];
  Expr v_x = surface(x, y)[3], v_y = surface(x, y)[4], v_z = surface(x, y)[5];
  Expr alpha = surface(x, y)[6];
  Expr lx = lights(0, light) - px, ly = lights(1, light) - py, lz = lights(2, light) - pz;
  Expr light_scale = inverse_length(lx * lx + ly * ly + lz * lz);
  lx *= light_scale, ly *= light_scale, lz *= light_scale;
  Expr cos_normal = n_x * lx + n_y * ly + n_z * lz;
  Expr kx = 2 * cos_normal * n_x - lx, ky = 2 * cos_normal * n_y - ly,
       kz = 2 * cos_normal * n_z - lz;
  Expr cos_reflect = Halide::max(kx * v_x + ky * v_y + kz * v_z, 0.0f);
  Expr lobe = fast ? Halide::fast_pow(cos_reflect, alpha) : Halide::pow(cos_reflect, alpha);
  Expr lit = cos_normal > 0;
  Expr diffuse = Halide::select(lit, cos_normal, 0.0f);
  Expr specular = Halide::select(lit, lobe, 0.0f);
  Func sums("sums");
  sums(x, y) = Tuple(0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f);
  std::vector<Expr> updated;
  for (int channel = 0; channel < 3; ++channel) {
    updated.push_back(sums(x, y)[channel] + diffuse * lights(3 + channel, light));
  }
  for (int channel = 0; channel < 3; ++channel) {
    updated.push_back(sums(x, y)[3 + channel] + specular * lights(3 + channel, light));
  }
  sums(x, y) = Tuple(updated);

  Expr ambient_intensity =
      Halide::mux(c, {ambient_intensity_r, ambient_intensity_g, ambient_intensity_b});
  Expr shaded =
      materials(c, material) * ambient_intensity +
      materials(3 + c, material) * Halide::mux(c, {sums(x, y)[0], sums(x, y)[1], sums(x, y)[2]}) +
      materials(6 + c, material) * Halide::mux(c, {sums(x, y)[3], sums(x, y)[4], sums(x, y)[5]});
  out(x, y, c) = Halide::select(surface(x, y)[7] != 0, shaded,
                                Halide::mux(c, {background_r, background_g, background_b}));

  // Planar output (x, y, channel), as Image stores it.
  out.output_buffer().dim(0).set_stride(1);
  out.bound(c, 0, 3);
  if (schedule == "pairs") {
    // The schedule a Halide user writes: rows in parallel, x in vectors of the native
    // width, the three channels of a vector together, the per-pixel terms and the light
    // sums computed where they are stored, two vectors of pixels per step of the light
    // loop (the fastest on the AVX-512 machine: one vector per step was 1.1 to 1.35x
    // slower there).
    const int width = target.natural_vector_size<float>();
    Var pair("pair"), lane("lane");
    out.split(x, xo, xi, 2 * width)
        .reorder(xi, c, xo, y)
        .vectorize(xi, width)
        .unroll(c)
        .parallel(y);
    surface.compute_at(out, xo).vectorize(x, width);
    sums.compute_at(out, xo).vectorize(x, width);
    sums.update()
        .split(x, pair, lane, width)
        .reorder(lane, pair, light.x)
        .vectorize(lane)
        .unroll(pair);
  } else if (schedule == "vectors16") {
    // Plain vectors of 16 whatever the native width (two registers a step on AVX2), the
    // light sums per vector: the faster one on an AVX2 EPYC.
    out.split(x, xo, xi, 16).reorder(xi, c, xo, y).vectorize(xi, 16).unroll(c).parallel(y);
    surface.compute_at(out, xo).vectorize(x, 16);
    sums.compute_at(out, xo).vectorize(x, 16);
    sums.update().vectorize(x, 16);
  } else {
    // An autoscheduler (a plugin of Debian's Halide), given the benchmark's sizes.
    Halide::load_plugin(schedule);
    for (ImageParam* plane : {&position_x, &position_y, &position_z, &normal_x, &normal_y,
                              &normal_z, &material_index}) {
      plane->set_estimates({{0, 512}, {0, 512}});
    }
    lights.set_estimates({{0, 6}, {0, 64}});
    materials.set_estimates({{0, 10}, {0, 4}});
    for (Param<float>* p :
         {&observer_x, &observer_y, &observer_z, &background_r, &background_g, &background_b,
          &ambient_intensity_r, &ambient_intensity_g, &ambient_intensity_b}) {
      p->set_estimate(0.5f);
    }
    out.set_estimates({{0, 512}, {0, 512}, {0, 3}});
  }
}

// "mullapudi2016" of ".../libautoschedule_mullapudi2016.so"; the schedule itself otherwise.
std::string schedule_name(const std::string& schedule) {
  const std::string prefix = "libautoschedule_";
  const std::size_t at = schedule.rfind(prefix);
  if (at == std::string::npos) return schedule;
  const std::string rest = schedule.substr(at + prefix.size());
  return rest.substr(0, rest.find('.'));
}

// Halide 14's autoscheduler names by plugin.
std::string autoscheduler_of(const std::string& name) {
  if (name == "mullapudi2016") return "Mullapudi2016";
  if (name == "adams2019") return "Adams2019";
  if (name == "li2018") return "Li2018";
  return "";
}

std::vector<Halide::Argument> Pipeline::arguments() const {
  std::vector<Halide::Argument> arguments = {position_x, position_y, position_z,
                                             normal_x,   normal_y,   normal_z};
  if (several_materials) arguments.push_back(material_index);
  for (const Halide::Argument& argument : std::vector<Halide::Argument>{
           lights, materials, observer_x, observer_y, observer_z, background_r, background_g,
           background_b, ambient_intensity_r, ambient_intensity_g, ambient_intensity_b}) {
    arguments.push_back(argument);
  }
  return arguments;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: halide_phong_generator OUTPUT_DIR SCHEDULE...\n";
    return 2;
  }
  const std::string dir = argv[1];
  const char* chosen_target = std::getenv("PHONGCL_HALIDE_TARGET");
  const Halide::Target target =
      (chosen_target != nullptr && *chosen_target ? Halide::Target(chosen_target)
                                                  : Halide::get_host_target())
          .with_feature(Halide::Target::NoRuntime);
  std::ofstream table(dir + "/halide_schedules.h");
  std::string entries;
  for (int a = 2; a < argc; ++a) {
    const std::string schedule = argv[a];
    const std::string name = schedule_name(schedule);
    std::string functions[4];
    int f = 0;
    for (bool fast : {false, true}) {
      for (bool several : {false, true}) {
        const std::string function = std::string("halide_phong_") + (fast ? "fast_pow" : "pow") +
                                     (several ? "_materials" : "") + "_" + name;
        Pipeline pipeline(fast, several, target, schedule);
        if (const std::string autoscheduler = autoscheduler_of(name); !autoscheduler.empty()) {
          Halide::Pipeline(pipeline.out)
              .auto_schedule(autoscheduler, target, Halide::MachineParams(2, 16 << 20, 40));
        }
        pipeline.out.compile_to_static_library(dir + "/" + function, pipeline.arguments(), function,
                                               target);
        table << "#include \"" << function << ".h\"\n";
        functions[f++] = function;
      }
    }
    // pow, pow with materials, fast_pow, fast_pow with materials.
    entries += "    {\"" + name + "\", " + functions[0] + ", " + functions[1] + ", " +
               functions[2] + ", " + functions[3] + "},\n";
  }
  const std::string first = schedule_name(argv[2]);
  table << "// Generated by halide_phong_generator: every schedule's four pipelines.\n"
        << "struct HalideSchedule {\n  const char* name;\n"
        << "  decltype(&halide_phong_pow_" << first << ") pow;\n"
        << "  decltype(&halide_phong_pow_materials_" << first << ") pow_materials;\n"
        << "  decltype(&halide_phong_fast_pow_" << first << ") fast_pow;\n"
        << "  decltype(&halide_phong_fast_pow_materials_" << first << ") fast_pow_materials;\n"
        << "};\n"
        << "static const HalideSchedule kHalideSchedules[] = {\n"
        << entries << "};\n";
  table.close();
  if (!table) {
    std::cerr << "halide_phong_generator: cannot write " << dir << "/halide_schedules.h\n";
    return 1;
  }
  Halide::compile_standalone_runtime(dir + "/halide_runtime.o",
                                     target.without_feature(Halide::Target::NoRuntime));
  return 0;
}
