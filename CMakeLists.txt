cmake_minimum_required(VERSION 3.20)
project(phongcl VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PHONGCL_WERROR "Treat compiler warnings as errors" OFF)
# The tests and benchmarks are built where their libraries are (scripts/install-deps.sh
# --all); the library, the tool and the demo need neither (scripts/install-deps.sh).
find_package(GTest QUIET)       # googletest / libgtest-dev
find_package(benchmark QUIET)   # libbenchmark-dev
option(PHONGCL_BUILD_TESTS "Build the GoogleTest suite" ${GTest_FOUND})
option(PHONGCL_BUILD_BENCH "Build the Google Benchmark sweep" ${benchmark_FOUND})
if(NOT PHONGCL_BUILD_TESTS OR NOT PHONGCL_BUILD_BENCH)
  message(STATUS "Without GoogleTest or Google Benchmark: tests ${PHONGCL_BUILD_TESTS}, "
                 "benchmarks ${PHONGCL_BUILD_BENCH} (scripts/install-deps.sh --all installs them)")
endif()
option(PHONGCL_SANITIZE "Build everything with AddressSanitizer and UBSan" OFF)
option(PHONGCL_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
if(PHONGCL_SANITIZE OR PHONGCL_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PHONGCL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PHONGCL_FUZZ=ON needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in the library too
endif()

include(GNUInstallDirs)
# The installed tool finds the installed library next to it.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Dependencies, all from Debian 12 packages (README, docs/building.md).
find_package(OpenCL REQUIRED)                           # ocl-icd-opencl-dev, opencl-headers
find_package(OpenCLHeaders REQUIRED)                    # opencl-c-headers
find_package(OpenCLHeadersCpp REQUIRED)                 # opencl-clhpp-headers
# OpenImageIO (libopenimageio-dev) by its header and libraries, not its CMake config:
# Debian 12's config also imports OpenImageIO's command-line tools and stops configuring
# where openimageio-tools (and the Qt it brings) is not installed, and it lists
# /usr/include/opencv4 whether OpenCV is there or not. Its headers include Imath's half.
find_path(OpenImageIO_INCLUDE_DIR OpenImageIO/imageio.h REQUIRED)
find_library(OpenImageIO_LIBRARY OpenImageIO REQUIRED)
find_library(OpenImageIO_Util_LIBRARY OpenImageIO_Util REQUIRED)
# Imath (libimath-dev, with OpenImageIO) the same way: its CMake config also imports the
# Python bindings, whose missing library it reports in a block of warnings.
find_path(Imath_INCLUDE_DIR Imath/half.h REQUIRED)
find_library(Imath_LIBRARY NAMES Imath-3_1 Imath REQUIRED)
add_library(OpenImageIO::OpenImageIO INTERFACE IMPORTED)
target_include_directories(OpenImageIO::OpenImageIO
  INTERFACE ${OpenImageIO_INCLUDE_DIR} ${Imath_INCLUDE_DIR})
target_link_libraries(OpenImageIO::OpenImageIO
  INTERFACE ${OpenImageIO_LIBRARY} ${OpenImageIO_Util_LIBRARY} ${Imath_LIBRARY})
find_package(nlohmann_json 3 CONFIG REQUIRED)           # nlohmann-json3-dev
find_package(simdjson CONFIG REQUIRED)                  # libsimdjson-dev: reading scenes
find_package(CLI11 CONFIG REQUIRED)                     # libcli11-dev
find_package(Threads REQUIRED)

# Aggregates leave their later members to their default initializers (Light{position,
# intensity}), which -Wextra's missing-field-initializers would flag.
set(PHONGCL_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wno-missing-field-initializers)
if(PHONGCL_WERROR)
  list(APPEND PHONGCL_WARNINGS -Werror)
endif()

# Kernels are embedded as string literals: nothing is read from disk at run time.
set(PHONGCL_KERNELS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/phong.cl)
set(PHONGCL_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${PHONGCL_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${PHONGCL_EMBEDDED} "-DINPUTS=${PHONGCL_KERNELS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${PHONGCL_KERNELS} ${CMAKE_CURRENT_SOURCE_DIR}/kernels/layout.h
          ${CMAKE_CURRENT_SOURCE_DIR}/kernels/accuracy.h
          ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels")

set(PHONGCL_PRIVATE_INCLUDES
  ${CMAKE_CURRENT_SOURCE_DIR}/host/opencl ${CMAKE_CURRENT_SOURCE_DIR}/host/io
  ${CMAKE_CURRENT_SOURCE_DIR}/host/shading ${CMAKE_CURRENT_SOURCE_DIR}/host/scenes
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
# The library's objects are compiled once, with hidden visibility: libphongcl.so exports
# only what include/phongcl marks PHONGCL_API. The tests and benchmarks that reach the
# library's internals (host/) link the same objects as the static phongcl_internal.
add_library(phongcl_objects OBJECT
  host/opencl/error.cpp
  host/shading/types.cpp
  host/opencl/devices.cpp
  host/opencl/program_cache.cpp
  host/shading/context.cpp
  host/opencl/queue_pool.cpp
  host/shading/async.cpp
  host/shading/bands.cpp
  host/shading/device_group.cpp
  host/shading/sequence.cpp
  host/shading/shade_to_exr.cpp
  host/io/scene_io.cpp
  host/io/exr_check.cpp
  host/io/gbuffer_io.cpp
  host/io/image_io.cpp
  host/io/atomic_file.cpp
  host/scenes/scenes.cpp
  host/shading/compare.cpp
  host/shading/culling.cpp
  host/shading/tuning.cpp
  ${PHONGCL_EMBEDDED})
set_target_properties(phongcl_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# host/ by role: opencl/ (devices, programs, queues, errors), io/ (files), shading/ (a
# shade and what serves it), scenes/ (procedural scenes). The stress cases are testing/'s.
target_include_directories(phongcl_objects
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${PHONGCL_PRIVATE_INCLUDES})
set(PHONGCL_OPENCL_DEFINITIONS
  CL_HPP_ENABLE_EXCEPTIONS CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
target_compile_definitions(phongcl_objects PRIVATE ${PHONGCL_OPENCL_DEFINITIONS}
  PHONGCL_VERSION="${PROJECT_VERSION}")
target_compile_options(phongcl_objects PRIVATE ${PHONGCL_WARNINGS})
set(PHONGCL_DEPENDENCIES OpenCL::OpenCL OpenCL::HeadersCpp OpenImageIO::OpenImageIO
  nlohmann_json::nlohmann_json simdjson::simdjson Threads::Threads)
target_link_libraries(phongcl_objects PRIVATE ${PHONGCL_DEPENDENCIES})

add_library(phongcl SHARED $<TARGET_OBJECTS:phongcl_objects>)
add_library(phongcl::phongcl ALIAS phongcl)
# Before 1.0 every minor version may break the ABI (docs/api.md, Changes): libphongcl.so.0.2.
set_target_properties(phongcl PROPERTIES VERSION ${PROJECT_VERSION}
                                         SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# Nothing outside namespace phongcl leaves libphongcl.so (cmake/phongcl.map): the std::
# templates the library instantiates are visible by libstdc++'s own declarations.
set(PHONGCL_VERSION_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/cmake/phongcl.map)
target_link_options(phongcl PRIVATE "LINKER:--version-script=${PHONGCL_VERSION_SCRIPT}")
set_property(TARGET phongcl APPEND PROPERTY LINK_DEPENDS ${PHONGCL_VERSION_SCRIPT})
target_include_directories(phongcl
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(phongcl PRIVATE ${PHONGCL_DEPENDENCIES})

# Not installed: the same objects with every internal symbol, for tests and benchmarks.
add_library(phongcl_internal STATIC $<TARGET_OBJECTS:phongcl_objects>)
target_include_directories(phongcl_internal
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${PHONGCL_PRIVATE_INCLUDES})
target_compile_definitions(phongcl_internal PUBLIC ${PHONGCL_OPENCL_DEFINITIONS})
target_link_libraries(phongcl_internal PUBLIC ${PHONGCL_DEPENDENCIES})

# What the tests, the benchmarks and the tool's stress command use beside the API
# (phongcl_testing): not part of libphongcl, not installed.
add_subdirectory(testing)

# Several machines (docs/cli.md): Open MPI from Debian (openmpi-bin, libopenmpi-dev), an
# optional part of the tool; without it the tool is built without, and its MPI tests skip.
find_package(MPI COMPONENTS CXX)
option(PHONGCL_MPI "Build the tool's MPI rendering (mpirun -n N phongcl render ...)" ${MPI_CXX_FOUND})
# bench/plot.py in the tool as a string, for `phongcl bench --plot` (fed to python3).
set(PHONGCL_PLOT_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/plot_script.cpp)
add_custom_command(
  OUTPUT ${PHONGCL_PLOT_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${PHONGCL_PLOT_EMBEDDED}
          -DINPUTS=${CMAKE_CURRENT_SOURCE_DIR}/bench/plot.py
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/plot.py ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding bench/plot.py")
add_executable(phongcl_tool tools/phongcl.cpp tools/mpi_render.cpp ${PHONGCL_PLOT_EMBEDDED})
if(PHONGCL_MPI)
  target_link_libraries(phongcl_tool PRIVATE MPI::MPI_CXX)
  target_compile_definitions(phongcl_tool PRIVATE PHONGCL_HAVE_MPI)
endif()
set_target_properties(phongcl_tool PROPERTIES OUTPUT_NAME phongcl)
target_compile_options(phongcl_tool PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_tool PRIVATE phongcl_testing phongcl CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(phongcl_tool PRIVATE PHONGCL_VERSION="${PROJECT_VERSION}")

# Synthetic frame sequences for scripts/sequence_bench.sh (not installed).
add_executable(phongcl_make_frames tools/make_frames.cpp)
target_compile_options(phongcl_make_frames PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_make_frames PRIVATE phongcl)

# Install: find_package(phongcl CONFIG REQUIRED) then link phongcl::phongcl.
include(CMakePackageConfigHelpers)
install(TARGETS phongcl EXPORT phongclTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS phongcl_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/phongcl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT phongclTargets NAMESPACE phongcl::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/phongcl)
configure_package_config_file(cmake/phongclConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/phongclConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/phongcl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/phongclConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/phongclConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/phongclConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/phongcl)
# And for builds without CMake: pkg-config --cflags --libs phongcl. The prefix is found
# from the .pc file's own place, so `cmake --install --prefix P` anywhere works.
file(RELATIVE_PATH PHONGCL_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" PHONGCL_PC_TO_PREFIX "${PHONGCL_PC_TO_PREFIX}")
configure_file(cmake/phongcl.pc.in ${CMAKE_CURRENT_BINARY_DIR}/phongcl.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/phongcl.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(PHONGCL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The Python module (an option there: PHONGCL_PYTHON).
add_subdirectory(python)
if(PHONGCL_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
