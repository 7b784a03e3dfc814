# ctest install.exports_only_the_api: libphongcl.so exports the API of include/phongcl and
# none of the library's internals (hidden visibility, PHONGCL_API).
execute_process(COMMAND nm -DC --defined-only ${LIBRARY} OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${LIBRARY}")
endif()
foreach(wanted "phongcl::Context::shade" "phongcl::load_gbuffer" "typeinfo for phongcl::Error"
               "phongcl::DeviceGroup::DeviceGroup" "phongcl::detail::program_build_count")
  string(FIND "${symbols}" "${wanted}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "libphongcl.so does not export ${wanted}")
  endif()
endforeach()
# Symbols of namespace phongcl whose own name is internal.
foreach(internal "phongcl::build_tile_lights" "phongcl::cached_program" "phongcl::QueuePool"
                 "nlohmann::" "simdjson::" "OpenImageIO_v")
  string(REGEX MATCH "[0-9a-f]+ [A-Za-z] ${internal}" found "${symbols}")
  if(found)
    message(FATAL_ERROR "libphongcl.so exports an internal symbol: ${found}")
  endif()
endforeach()
# And nothing outside namespace phongcl (cmake/phongcl.map): what is left once the lines of
# phongcl's functions, objects, typeinfo and vtables are taken out must be empty.
string(REGEX REPLACE
  "[0-9a-f]+ [A-Za-z] ((typeinfo name|typeinfo|vtable) for )?phongcl::[^\n]*\n" ""
  others "${symbols}")
string(STRIP "${others}" others)
if(NOT others STREQUAL "")
  message(FATAL_ERROR "libphongcl.so exports symbols outside namespace phongcl:\n${others}")
endif()
message(STATUS "libphongcl.so exports the API only")
