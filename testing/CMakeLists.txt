# phongcl_testing: the stress cases of docs/model.md for the tests and `phongcl stress`, and
# the benchmarks' statistics (phongcl/testing/measure.hpp) for bench/ and `phongcl bench`.
# An object library, so that each program takes its objects beside the phongcl it links
# (libphongcl for the tool, phongcl_internal for the tests) and never has two copies of
# the library's code.
add_library(phongcl_testing OBJECT stress.cpp)
target_include_directories(phongcl_testing
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include)
target_compile_options(phongcl_testing PRIVATE ${PHONGCL_WARNINGS})
