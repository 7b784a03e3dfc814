// The host binds the shading kernel's arguments by name (host/opencl/kernel_arguments.hpp): this
// checks every name and position against the kernel as the device compiler sees it, in
// every mode's build, so the two cannot drift apart.
#include "devices.hpp"           // private: all_opencl_devices
#include "kernel_arguments.hpp"  // private: the argument names
#include "program_cache.hpp"     // private: cached_program
#include "test_helpers.hpp"

namespace phongcl::kernels {
extern const char* const phong_source;
}

namespace phongcl::testing {
namespace {

TEST(KernelArguments, MatchTheKernelsSignature) {
  const cl::Device device = all_opencl_devices().at(std::size_t(shared_context().device().index));
  for (const char* mode : {"-DREAL_DOUBLE -DWIDTH=8", "-DWIDTH=16", "-DFAST -DWIDTH=16"}) {
    SCOPED_TRACE(mode);
    const cl::Program program = cached_program(
        device, kernels::phong_source, std::string("-cl-std=CL1.2 -cl-kernel-arg-info ") + mode);
    cl::Kernel kernel(program, "shade");
    ASSERT_EQ(kernel.getInfo<CL_KERNEL_NUM_ARGS>(), cl_uint{kKernelArgumentCount});
    for (cl_uint index = 0; index < kKernelArgumentCount; ++index) {
      std::string name = kernel.getArgInfo<CL_KERNEL_ARG_NAME>(index);
      name.erase(name.find_last_not_of('\0') + 1);  // some implementations count the NUL
      EXPECT_EQ(name, kKernelArgumentNames[index]) << "argument " << index;
    }
  }
}

}  // namespace
}  // namespace phongcl::testing
