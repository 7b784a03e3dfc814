// Test-only LD_PRELOAD shim: clGetDeviceInfo as the ICD loader answers it, except that
// "cl_khr_fp64" is blanked out of CL_DEVICE_EXTENSIONS (same length, so a size asked for
// first still fits). A program run with it sees devices without double precision. With
// PHONGCL_SHIM_MAX_ALLOC_BYTES=N set, CL_DEVICE_MAX_MEM_ALLOC_SIZE answers N too (a
// device whose largest buffer is small).
#include <CL/cl.h>
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>

extern "C" CL_API_ENTRY cl_int CL_API_CALL clGetDeviceInfo(cl_device_id device, cl_device_info name,
                                                           size_t size, void* value,
                                                           size_t* size_ret) {
  using Function = cl_int(CL_API_CALL*)(cl_device_id, cl_device_info, size_t, void*, size_t*);
  static const auto real = reinterpret_cast<Function>(dlsym(RTLD_NEXT, "clGetDeviceInfo"));
  const cl_int status = real(device, name, size, value, size_ret);
  if (status == CL_SUCCESS && name == CL_DEVICE_EXTENSIONS && value != nullptr) {
    char* text = static_cast<char*>(value);
    const char* const fp64 = "cl_khr_fp64";
    for (char* at = std::strstr(text, fp64); at != nullptr; at = std::strstr(at, fp64)) {
      std::memset(at, ' ', std::strlen(fp64));
    }
  }
  const char* max_alloc = std::getenv("PHONGCL_SHIM_MAX_ALLOC_BYTES");
  if (status == CL_SUCCESS && name == CL_DEVICE_MAX_MEM_ALLOC_SIZE && value != nullptr &&
      max_alloc != nullptr && size >= sizeof(cl_ulong)) {
    *static_cast<cl_ulong*>(value) = std::strtoull(max_alloc, nullptr, 10);
  }
  return status;
}
