// phongcl — Phong deferred shading of G-buffers with OpenCL.
//
//   phongcl::Context ctx;                                   // default device
//   phongcl::Scene   scene = phongcl::load_scene("scene.json");
//   phongcl::GBuffer gbuf  = phongcl::load_gbuffer("gbuffer.exr", scene);  // its colour passes
//   phongcl::Image   img   = ctx.shade(gbuf, scene);        // Mode::precise
//   phongcl::save_image(img, "out.exr");
#pragma once

#include <phongcl/async.hpp>
#include <phongcl/compare.hpp>
#include <phongcl/context.hpp>
#include <phongcl/device_group.hpp>
#include <phongcl/error.hpp>
#include <phongcl/io.hpp>
#include <phongcl/scenes.hpp>
#include <phongcl/sequence.hpp>
#include <phongcl/types.hpp>
#include <phongcl/tuning.hpp>
