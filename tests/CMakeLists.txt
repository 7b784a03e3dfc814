find_package(GTest REQUIRED)  # googletest / libgtest-dev
include(GoogleTest)

add_executable(phongcl_tests
  test_io.cpp
  test_closed_form.cpp
  test_compare.cpp
  test_degenerate.cpp
  test_against_reference.cpp
  test_context.cpp
  test_tool.cpp
  test_async.cpp
  test_device_group.cpp
  test_sequence.cpp
  test_stress.cpp
  test_culling.cpp
  test_bad_input.cpp
  test_soak.cpp
  test_device_faults.cpp
  test_kernel_arguments.cpp
  test_light_types.cpp
  test_tuning.cpp
  test_renderer_files.cpp
  test_host_paths.cpp
  test_faults.cpp)
target_compile_options(phongcl_tests PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_tests PRIVATE phongcl_testing phongcl_internal GTest::gtest_main)
target_compile_definitions(phongcl_tests PRIVATE
  PHONGCL_TOOL_PATH="$<TARGET_FILE:phongcl_tool>" PHONGCL_VERSION="${PROJECT_VERSION}")
# The soak and device-fault tests reach private parts of the library (host/*.hpp, hence
# phongcl_internal), and
# preload a shim that hides cl_khr_fp64 (a device without double precision).
add_library(phongcl_no_fp64_shim MODULE no_fp64_shim.cpp)
target_compile_definitions(phongcl_no_fp64_shim PRIVATE CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(phongcl_no_fp64_shim PRIVATE OpenCL::Headers ${CMAKE_DL_LIBS})
add_dependencies(phongcl_tests phongcl_no_fp64_shim)
target_compile_definitions(phongcl_tests PRIVATE
  PHONGCL_NO_FP64_SHIM="$<TARGET_FILE:phongcl_no_fp64_shim>")
# One library call in a process of its own, for the tests of full disks and memory limits.
add_executable(phongcl_fault_probe fault_probe.cpp)
target_compile_options(phongcl_fault_probe PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_fault_probe PRIVATE phongcl)
add_dependencies(phongcl_tests phongcl_fault_probe)
# ... and where no file system can be mounted for them, a shim that fills a directory.
add_library(phongcl_full_disk_shim MODULE full_disk_shim.cpp)
target_link_libraries(phongcl_full_disk_shim PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(phongcl_tests phongcl_full_disk_shim)
# ... and a thread that blocks no signal, started before main (as OpenBLAS starts its own).
add_library(phongcl_early_thread_shim MODULE early_thread_shim.cpp)
target_link_libraries(phongcl_early_thread_shim PRIVATE Threads::Threads)
add_dependencies(phongcl_tests phongcl_early_thread_shim)
target_compile_definitions(phongcl_tests PRIVATE
  PHONGCL_FAULT_PROBE="$<TARGET_FILE:phongcl_fault_probe>"
  PHONGCL_FULL_DISK_SHIM="$<TARGET_FILE:phongcl_full_disk_shim>"
  PHONGCL_EARLY_THREAD_SHIM="$<TARGET_FILE:phongcl_early_thread_shim>")
gtest_discover_tests(phongcl_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The installed package works for a consumer that knows only docs/api.md.
add_test(NAME install.consumer_builds_and_runs
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install.consumer_builds_and_runs PROPERTIES TIMEOUT 600)
# ... and for one that builds with `g++ $(pkg-config --cflags --libs phongcl)`.
add_test(NAME install.pkgconfig_consumer_builds_and_runs
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/pkgconfig_test -DCONSUMER=pkg-config
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install.pkgconfig_consumer_builds_and_runs PROPERTIES TIMEOUT 600)

# The device-group tests once more on two PoCL devices of one platform (without it they
# split frames over two contexts on one device).
add_test(NAME device_group.two_pocl_devices COMMAND phongcl_tests --gtest_filter=DeviceGroup.*)
set_tests_properties(device_group.two_pocl_devices PROPERTIES
  ENVIRONMENT "POCL_DEVICES=pthread pthread" TIMEOUT 300)

# The accuracy-bearing suites on Intel's OpenCL CPU runtime where it is installed
# (scripts/install-intel-opencl.sh; skipped with a line saying so where it is not).
add_test(NAME intel.accuracy_suites
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/intel_opencl_test.sh $<TARGET_FILE:phongcl_tool>
          $<TARGET_FILE:phongcl_tests>)
set_tests_properties(intel.accuracy_suites PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The stress suite on a device without double precision: precise's and fast's bounds must
# hold there too (the shim hides cl_khr_fp64 from every device).
add_executable(phongcl_stress_without_fp64 stress_without_fp64.cpp)
target_compile_options(phongcl_stress_without_fp64 PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_stress_without_fp64 PRIVATE phongcl_testing phongcl GTest::gtest_main)
add_dependencies(phongcl_stress_without_fp64 phongcl_no_fp64_shim)
add_test(NAME stress.without_fp64 COMMAND phongcl_stress_without_fp64)
# Under ASan (scripts/sanitize.sh) a preloaded library comes before ASan's runtime, which
# ASan refuses unless told the order is wanted.
set_tests_properties(stress.without_fp64 PROPERTIES
  ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:phongcl_no_fp64_shim>"
  ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::verify_asan_link_order=0"
  TIMEOUT 300)

# The examples of docs/api.md: each is compiled, run, and must appear in the page verbatim.
foreach(example quickstart relight)
  add_executable(docs_example_${example} ${PROJECT_SOURCE_DIR}/docs/examples/${example}.cpp)
  target_compile_options(docs_example_${example} PRIVATE ${PHONGCL_WARNINGS})
  target_link_libraries(docs_example_${example} PRIVATE phongcl)
  add_test(NAME docs.example_${example}
    COMMAND ${CMAKE_COMMAND} -DEXAMPLE=$<TARGET_FILE:docs_example_${example}>
            -DSOURCE=${PROJECT_SOURCE_DIR}/docs/examples/${example}.cpp
            -DPAGE=${PROJECT_SOURCE_DIR}/docs/api.md -DTOOL=$<TARGET_FILE:phongcl_tool>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/docs_example_${example}_run
            -P ${CMAKE_CURRENT_SOURCE_DIR}/docs_example.cmake)
  set_tests_properties(docs.example_${example} PROPERTIES TIMEOUT 120)
endforeach()

# Every kernel variant on a tiny input, for scripts/oclgrind.sh (Oclgrind's checks).
add_executable(phongcl_variants shade_variants.cpp)
target_compile_options(phongcl_variants PRIVATE ${PHONGCL_WARNINGS})
target_link_libraries(phongcl_variants PRIVATE phongcl)

# libFuzzer targets (clang only): scripts/fuzz.sh.
if(PHONGCL_FUZZ)
  add_subdirectory(fuzz)
endif()

# The mutation list (scripts/mutation.sh) must still name texts that are in the sources: a
# refactoring that moves one fails here, not at the end of CI's mutation stage.
add_test(NAME mutation.list_matches_the_sources
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/mutation.sh --check)

add_test(NAME install.exports_only_the_api
  COMMAND ${CMAKE_COMMAND} -DLIBRARY=$<TARGET_FILE:phongcl> -P ${CMAKE_CURRENT_SOURCE_DIR}/exports.cmake)

# Several ranks through Open MPI (docs/cli.md): only where the tool is built with MPI.
if(PHONGCL_MPI)
  foreach(ranks 2 3)
    add_test(NAME mpi.render_ranks_${ranks}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_render_test.sh ${MPIEXEC_EXECUTABLE}
              $<TARGET_FILE:phongcl_tool> $<TARGET_FILE:phongcl_make_frames>
              ${CMAKE_CURRENT_BINARY_DIR}/mpi_${ranks} ${ranks})
    # Open MPI refuses root (CI's fresh machines run as root) unless told twice.
    set_tests_properties(mpi.render_ranks_${ranks} PROPERTIES TIMEOUT 300
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endforeach()
  # The same checks with the ranks on two hosts (network namespaces; skipped where they
  # cannot be made).
  add_test(NAME mpi.two_hosts
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_two_hosts_test.sh ${MPIEXEC_EXECUTABLE}
            $<TARGET_FILE:phongcl_tool> $<TARGET_FILE:phongcl_make_frames>
            ${CMAKE_CURRENT_BINARY_DIR}/mpi_two_hosts 3)
  set_tests_properties(mpi.two_hosts PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
else()
  message(STATUS "MPI not found: the tool is built without it and the mpi.* tests are left out")
endif()
