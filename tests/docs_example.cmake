# Runs one example of docs/api.md in an empty directory holding the demo's G-buffer and
# scene (as gbuffer.exr and scene.json), and checks that the page shows its source as it is.
# Variables: EXAMPLE (the built program), SOURCE, PAGE, TOOL (phongcl), WORK_DIR.
file(READ ${SOURCE} source)
file(READ ${PAGE} page)
string(FIND "${page}" "${source}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${PAGE} does not show ${SOURCE} as it is: update the page")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(COMMAND ${TOOL} demo --out demo.png --gbuffer-out gbuffer.exr
                        --scene-out scene.json
                WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE result)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "phongcl demo failed (${result})")
endif()
execute_process(COMMAND ${EXAMPLE} WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE result)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "${EXAMPLE} failed (${result})")
endif()
