# Benchmarks (not tests): the Google Benchmark sweep phongcl_bench and the tables
# phongcl_ratios, both against plain C++ baselines. scripts/bench.sh runs them.
find_package(benchmark REQUIRED)  # libbenchmark-dev
find_package(OpenMP REQUIRED)     # comes with g++

# The baselines are "the strongest plain C++ a user would write": only they get these
# flags, so the library and the rest of the benchmark build as usual.
add_library(phongcl_baselines STATIC baselines.cpp)
target_compile_options(phongcl_baselines PRIVATE ${PHONGCL_WARNINGS} -O3 -march=native -ffast-math)
target_link_libraries(phongcl_baselines PUBLIC phongcl PRIVATE OpenMP::OpenMP_CXX)

set(FMA_PEAK_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/fma_peak_kernel.cpp)
add_custom_command(
  OUTPUT ${FMA_PEAK_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${FMA_PEAK_EMBEDDED}
          -DINPUTS=${PROJECT_SOURCE_DIR}/kernels/fma_peak.cl
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/kernels/fma_peak.cl ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding the FMA peak kernel")

add_library(phongcl_bench_support STATIC variants.cpp fma_peak.cpp ${FMA_PEAK_EMBEDDED})
# The Halide peer (libhalide14-0-dev), where it is installed; without it the benchmarks
# build and run without those rows.
# Found by hand: Debian's HalideConfig.cmake loads LLVM's CMake config, which needs a C
# compiler enabled and LLVM's own dependencies, none of which the JIT library needs.
find_path(HALIDE_INCLUDE_DIR Halide.h PATH_SUFFIXES halide14)
find_library(HALIDE_LIBRARY NAMES Halide14 Halide)
if(HALIDE_INCLUDE_DIR AND HALIDE_LIBRARY)
  message(STATUS "Halide: ${HALIDE_LIBRARY}")
  # Ahead of time: the generator links Halide (and its LLVM 14) and runs at build time;
  # the benchmarks link only the generated pipelines and runtime, since LLVM 14 and PoCL's
  # LLVM 15 in one process crash in each other's symbols.
  add_executable(halide_phong_generator halide_phong_generator.cpp)
  target_include_directories(halide_phong_generator SYSTEM PRIVATE ${HALIDE_INCLUDE_DIR})
  target_link_libraries(halide_phong_generator PRIVATE ${HALIDE_LIBRARY} ${CMAKE_DL_LIBS})
  set(HALIDE_OUT ${CMAKE_CURRENT_BINARY_DIR}/halide)
  # The peer's schedules (bench/halide_phong_generator.cpp): the benchmarks take the fastest
  # on the CPU. Debian's autoschedulers where their plugins are installed.
  set(HALIDE_SCHEDULES pairs vectors16)
  set(HALIDE_SCHEDULE_NAMES pairs vectors16)
  get_filename_component(HALIDE_LIBRARY_DIR ${HALIDE_LIBRARY} DIRECTORY)
  foreach(autoscheduler mullapudi2016)
    find_file(HALIDE_PLUGIN_${autoscheduler} libautoschedule_${autoscheduler}.so
              PATHS ${HALIDE_LIBRARY_DIR}/halide14 ${HALIDE_LIBRARY_DIR} NO_DEFAULT_PATH)
    if(HALIDE_PLUGIN_${autoscheduler})
      list(APPEND HALIDE_SCHEDULES ${HALIDE_PLUGIN_${autoscheduler}})
      list(APPEND HALIDE_SCHEDULE_NAMES ${autoscheduler})
    endif()
  endforeach()
  set(HALIDE_PIPELINES)
  foreach(schedule IN LISTS HALIDE_SCHEDULE_NAMES)
    foreach(kind pow pow_materials fast_pow fast_pow_materials)
      list(APPEND HALIDE_PIPELINES halide_phong_${kind}_${schedule})
    endforeach()
  endforeach()
  set(HALIDE_OUTPUTS ${HALIDE_OUT}/halide_runtime.o ${HALIDE_OUT}/halide_schedules.h)
  foreach(pipeline IN LISTS HALIDE_PIPELINES)
    list(APPEND HALIDE_OUTPUTS ${HALIDE_OUT}/${pipeline}.a ${HALIDE_OUT}/${pipeline}.h)
  endforeach()
  # PHONGCL_HALIDE_TARGET (e.g. x86-64-linux-avx2-fma) compiles the peer for another CPU
  # than this one, to measure it where that CPU is at hand.
  set(PHONGCL_HALIDE_TARGET "" CACHE STRING "Halide target of the peer (default: this CPU)")
  add_custom_command(
    OUTPUT ${HALIDE_OUTPUTS}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${HALIDE_OUT}
    COMMAND ${CMAKE_COMMAND} -E env PHONGCL_HALIDE_TARGET=${PHONGCL_HALIDE_TARGET}
            $<TARGET_FILE:halide_phong_generator> ${HALIDE_OUT} ${HALIDE_SCHEDULES}
    DEPENDS halide_phong_generator
    COMMENT "Compiling the Halide pipelines for this machine")
  add_custom_target(halide_pipelines DEPENDS ${HALIDE_OUTPUTS})
  # The peer on its own, for the benchmarks and for `phongcl bench` (its Halide rows).
  add_library(phongcl_halide_peer STATIC halide_baseline.cpp)
  add_dependencies(phongcl_halide_peer halide_pipelines)
  target_compile_options(phongcl_halide_peer PRIVATE ${PHONGCL_WARNINGS})
  target_compile_definitions(phongcl_halide_peer PUBLIC PHONGCL_HAVE_HALIDE)
  target_include_directories(phongcl_halide_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(phongcl_halide_peer SYSTEM PRIVATE ${HALIDE_INCLUDE_DIR} ${HALIDE_OUT})
  target_link_libraries(phongcl_halide_peer PUBLIC phongcl PRIVATE phongcl_baselines)
  foreach(pipeline IN LISTS HALIDE_PIPELINES)
    target_link_libraries(phongcl_halide_peer PRIVATE ${HALIDE_OUT}/${pipeline}.a)
  endforeach()
  # The runtime after the pipelines that call it.
  target_link_libraries(phongcl_halide_peer
    PRIVATE ${HALIDE_OUT}/halide_runtime.o Threads::Threads ${CMAKE_DL_LIBS})
  target_link_libraries(phongcl_bench_support PUBLIC phongcl_halide_peer)
  target_link_libraries(phongcl_tool PRIVATE phongcl_halide_peer)
else()
  message(STATUS "Halide 14 not found: the benchmarks have no Halide rows")
endif()
target_compile_options(phongcl_bench_support PRIVATE ${PHONGCL_WARNINGS})
target_compile_definitions(phongcl_bench_support PRIVATE
  CL_HPP_ENABLE_EXCEPTIONS CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(phongcl_bench_support
  PUBLIC phongcl_testing phongcl PRIVATE phongcl_baselines OpenCL::OpenCL OpenCL::HeadersCpp)

add_executable(phongcl_bench phongcl_bench.cpp)
target_compile_options(phongcl_bench PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_bench PRIVATE phongcl_bench_support benchmark::benchmark)

add_executable(phongcl_ratios phongcl_ratios.cpp)
target_compile_options(phongcl_ratios PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_ratios
  PRIVATE phongcl_bench_support CLI11::CLI11 nlohmann_json::nlohmann_json)

# One small smoke test that the table runs end to end (a few seconds); the benchmarks
# themselves are not tests.
if(PHONGCL_BUILD_TESTS)
  add_test(NAME bench.ratios_smoke
    COMMAND phongcl_ratios --size 64 --lights 4 --repeat 1
            --out ${CMAKE_CURRENT_BINARY_DIR}/ratios_smoke.json)
  set_tests_properties(bench.ratios_smoke PROPERTIES TIMEOUT 60 FIXTURES_SETUP ratios_json)
  # bench/plot.py on what phongcl_ratios wrote (scripts/bench.sh's last step), with
  # Debian's python3 as scripts/bench.sh runs it, where it has python3-matplotlib.
  find_program(PHONGCL_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(PHONGCL_DEBIAN_PYTHON3)
    execute_process(COMMAND ${PHONGCL_DEBIAN_PYTHON3} -c "import matplotlib"
      RESULT_VARIABLE PHONGCL_NO_MATPLOTLIB OUTPUT_QUIET ERROR_QUIET)
  endif()
  if(PHONGCL_DEBIAN_PYTHON3 AND PHONGCL_NO_MATPLOTLIB EQUAL 0)
    add_test(NAME bench.plot_ratios
      COMMAND ${CMAKE_COMMAND} -DPYTHON=${PHONGCL_DEBIAN_PYTHON3}
              -DPLOT=${CMAKE_CURRENT_SOURCE_DIR}/plot.py
              -DRATIOS=${CMAKE_CURRENT_BINARY_DIR}/ratios_smoke.json
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/ratios_smoke.png
              -P ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.cmake)
    set_tests_properties(bench.plot_ratios PROPERTIES TIMEOUT 60 FIXTURES_REQUIRED ratios_json)
  else()
    message(STATUS "python3 with matplotlib not found: no test bench.plot_ratios")
  endif()
endif()

add_executable(phongcl_skips phongcl_skips.cpp)
target_compile_options(phongcl_skips PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_skips
  PRIVATE phongcl_bench_support phongcl_baselines CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(phongcl_light_types phongcl_light_types.cpp)
target_compile_options(phongcl_light_types PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_light_types
  PRIVATE phongcl_testing phongcl CLI11::CLI11 nlohmann_json::nlohmann_json)
if(PHONGCL_BUILD_TESTS)
  add_test(NAME bench.light_types_smoke
    COMMAND phongcl_light_types --size 64 --lights 4 --repeat 1
            --out ${CMAKE_CURRENT_BINARY_DIR}/light_types_smoke.json)
  set_tests_properties(bench.light_types_smoke PROPERTIES TIMEOUT 120)
endif()

add_executable(phongcl_many_lights phongcl_many_lights.cpp)
target_compile_options(phongcl_many_lights PRIVATE ${PHONGCL_WARNINGS})
target_include_directories(phongcl_many_lights PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(phongcl_many_lights PRIVATE phongcl_testing phongcl CLI11::CLI11
  nlohmann_json::nlohmann_json Threads::Threads)
if(PHONGCL_BUILD_TESTS)
  add_test(NAME bench.many_lights_smoke
    COMMAND phongcl_many_lights --size 64 --lights 64,256 --repeat 1 --samples 50
            --out ${CMAKE_CURRENT_BINARY_DIR}/many_lights_smoke.json)
  set_tests_properties(bench.many_lights_smoke PROPERTIES TIMEOUT 120)
endif()

add_executable(phongcl_scene_files phongcl_scene_files.cpp)
target_compile_options(phongcl_scene_files PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_scene_files
  PRIVATE phongcl_testing phongcl CLI11::CLI11 nlohmann_json::nlohmann_json)
if(PHONGCL_BUILD_TESTS)
  add_test(NAME bench.scene_files_smoke
    COMMAND phongcl_scene_files --lights 1000 --job-lights 64 --size 32 --repeat 1
            --dir ${CMAKE_CURRENT_BINARY_DIR}/scene_files_smoke
            --out ${CMAKE_CURRENT_BINARY_DIR}/scene_files_smoke.json)
  set_tests_properties(bench.scene_files_smoke PROPERTIES TIMEOUT 120)
endif()
