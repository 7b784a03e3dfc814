# The Python module phongcl (docs/python.md): pybind11 (pybind11-dev) over libphongcl, for the
# Python whose development files are found (python3-dev; numpy and, for the tests, pytest:
# python3-numpy, python3-pytest). Built by default where both are found, but not in the
# sanitizer and fuzzing builds: an ASan-built module cannot be loaded into a python that
# is not (ASan's runtime must come first).
if(PHONGCL_SANITIZE OR PHONGCL_FUZZ)
  set(python_default OFF)
else()
  # Debian's own interpreter, the one install-deps.sh installs numpy and pytest for, also
  # where another python3 (pyenv, conda) comes first in PATH; -DPython_EXECUTABLE=... picks
  # another. pip (scikit-build-core, pyproject.toml) names the interpreter it builds for.
  if(NOT DEFINED SKBUILD AND NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3.7 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    find_package(pybind11 2.6 CONFIG)
  endif()
  if(Python_FOUND AND pybind11_FOUND)
    set(python_default ON)
  else()
    set(python_default OFF)
    message(STATUS "Python development files or pybind11 not found: no Python module "
                   "(python3-dev, pybind11-dev)")
  endif()
endif()
option(PHONGCL_PYTHON "Build the Python module phongcl (pybind11)" ${python_default})
if(NOT PHONGCL_PYTHON)
  return()
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "PHONGCL_PYTHON=ON needs Python's development files and pybind11 "
                      "(python3-dev, pybind11-dev)")
endif()

# The package as Python imports it: phongcl/ holds __init__.py, the stubs and _phongcl.*.so,
# in the build tree as where it is installed.
set(python_files phongcl/__init__.py phongcl/_phongcl.pyi phongcl/py.typed)
foreach(file ${python_files})
  configure_file(${file} ${CMAKE_CURRENT_BINARY_DIR}/${file} COPYONLY)
endforeach()
pybind11_add_module(phongcl_python MODULE phongcl_module.cpp)
set_target_properties(phongcl_python PROPERTIES OUTPUT_NAME _phongcl
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/phongcl)
target_compile_options(phongcl_python PRIVATE ${PHONGCL_WARNINGS})
# host/io for the file readers' rule for material indices (image_file.hpp), whose header
# includes OpenImageIO's.
target_include_directories(phongcl_python PRIVATE ${PROJECT_SOURCE_DIR}/host/io)
target_link_libraries(phongcl_python PRIVATE phongcl OpenImageIO::OpenImageIO)

if(SKBUILD)
  # pip install . (pyproject.toml installs only this component): the package with
  # libphongcl beside the module.
  set_target_properties(phongcl_python PROPERTIES INSTALL_RPATH "$ORIGIN")
  install(TARGETS phongcl_python phongcl LIBRARY DESTINATION phongcl COMPONENT python)
  install(FILES ${python_files} DESTINATION phongcl COMPONENT python)
else()
  # With the package: lib/python3.X/dist-packages (Debian's place, on its python3's path for
  # the prefix /usr/local) or site-packages where the interpreter uses that.
  execute_process(COMMAND ${Python_EXECUTABLE} -c
    "import sys; print('dist-packages' if any(p.endswith('dist-packages') for p in sys.path) else 'site-packages')"
    OUTPUT_VARIABLE python_packages OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(PHONGCL_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/${python_packages}"
    CACHE STRING "Where the Python package phongcl is installed, relative to the prefix")
  file(RELATIVE_PATH module_to_library /${PHONGCL_PYTHON_INSTALL_DIR}/phongcl
       /${CMAKE_INSTALL_LIBDIR})
  set_target_properties(phongcl_python PROPERTIES INSTALL_RPATH "$ORIGIN/${module_to_library}")
  install(TARGETS phongcl_python LIBRARY DESTINATION ${PHONGCL_PYTHON_INSTALL_DIR}/phongcl)
  install(FILES ${python_files} DESTINATION ${PHONGCL_PYTHON_INSTALL_DIR}/phongcl)
endif()

if(PHONGCL_BUILD_TESTS)
  # Writes a Blender-style multilayer EXR from a G-buffer file, for the tests.
  add_executable(phongcl_python_blender_exr tests/blender_exr.cpp)
  target_compile_options(phongcl_python_blender_exr PRIVATE ${PHONGCL_WARNINGS})
  target_link_libraries(phongcl_python_blender_exr PRIVATE OpenImageIO::OpenImageIO)
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;PHONGCL_TOOL=$<TARGET_FILE:phongcl_tool>;PHONGCL_BLENDER_EXR=$<TARGET_FILE:phongcl_python_blender_exr>;PHONGCL_BUILD_DIR=${PROJECT_BINARY_DIR}")
endif()
