# Installs phongcl into a scratch prefix, builds tests/consumer against it, and runs it on
# the demo's G-buffer and scene. Variables: BUILD_DIR, SOURCE_DIR, WORK_DIR, and CONSUMER:
# unset, builds with find_package(phongcl CONFIG REQUIRED); "pkg-config", with
# `g++ main.cpp $(pkg-config --cflags --libs phongcl)`.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "failed (${result}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR}/run)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
if(CONSUMER STREQUAL "pkg-config")
  file(GLOB_RECURSE pc_file ${WORK_DIR}/prefix/*/pkgconfig/phongcl.pc)
  if(NOT pc_file)
    message(FATAL_ERROR "phongcl.pc was not installed under ${WORK_DIR}/prefix")
  endif()
  get_filename_component(pc_dir ${pc_file} DIRECTORY)
  set(ENV{PKG_CONFIG_PATH} ${pc_dir})
  file(MAKE_DIRECTORY ${WORK_DIR}/consumer)
  # The user's own -std stays (the .pc file sets none), and the program starts without
  # LD_LIBRARY_PATH: the .pc file's Libs carry the run path of the installed library.
  run(sh -c "g++ -std=c++20 -o ${WORK_DIR}/consumer/consumer \
             ${SOURCE_DIR}/tests/consumer/main.cpp $(pkg-config --cflags --libs phongcl)")
  execute_process(COMMAND sh -c "pkg-config --cflags phongcl | grep -q -- -std="
                  RESULT_VARIABLE has_std)
  if(has_std EQUAL 0)
    message(FATAL_ERROR "phongcl.pc's Cflags set -std, overriding the user's")
  endif()
else()
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/consumer
      -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release)
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer)
endif()
# The installed tool writes the inputs the snippet reads.
run(${WORK_DIR}/prefix/bin/phongcl demo --out ${WORK_DIR}/run/demo.png
    --gbuffer-out ${WORK_DIR}/run/gbuffer.exr --scene-out ${WORK_DIR}/run/scene.json)
execute_process(COMMAND ${WORK_DIR}/consumer/consumer WORKING_DIRECTORY ${WORK_DIR}/run
                RESULT_VARIABLE result ERROR_VARIABLE err)
if(NOT result EQUAL 0 OR NOT EXISTS ${WORK_DIR}/run/out.exr)
  message(FATAL_ERROR "the consumer failed (${result}): ${err}")
endif()
# Its output equals the tool's render of the same inputs.
run(${WORK_DIR}/prefix/bin/phongcl render --gbuffer ${WORK_DIR}/run/gbuffer.exr
    --scene ${WORK_DIR}/run/scene.json --out ${WORK_DIR}/run/tool.exr)
file(SHA256 ${WORK_DIR}/run/out.exr consumer_hash)
file(SHA256 ${WORK_DIR}/run/tool.exr tool_hash)
if(NOT consumer_hash STREQUAL tool_hash)
  message(FATAL_ERROR "the consumer's out.exr differs from phongcl render's")
endif()
message(STATUS "installed package found, linked and run: out.exr matches phongcl render")
