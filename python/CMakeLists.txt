# The `brickfmt` Python package: a thin pybind11 layer (src/) over the library's
# public API plus a pure-Python part (brickfmt/), assembled in the build tree at
# ${CMAKE_CURRENT_BINARY_DIR}/brickfmt so that tests (and users) can run it from
# there with PYTHONPATH=<build>/python. Built for Debian's /usr/bin/python3.
if(BRICKFMT_SANITIZE)
  message(STATUS "brickfmt Python module: not built in sanitizer builds (python3 is not built with ASan)")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)  # Debian's, with python3-numpy; not a pyenv/venv one earlier on PATH
endif()
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "brickfmt Python module: not built (needs python3-dev and pybind11-dev; scripts/setup.sh installs them)")
  return()
endif()
message(STATUS "brickfmt Python module: for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

set(src ${CMAKE_CURRENT_SOURCE_DIR}/src)
set(shared_sources ${src}/py_errors.cpp ${src}/py_dtype.cpp ${src}/py_build.cpp ${src}/py_sources.cpp)
# The core: reading, rebricking, converting from memory. Depends on libbrickfmt only.
pybind11_add_module(_brickfmt MODULE NO_EXTRAS ${src}/module.cpp ${src}/py_reader.cpp ${src}/py_rebrick.cpp
  ${src}/py_convert.cpp ${src}/py_series.cpp ${shared_sources})
target_link_libraries(_brickfmt PRIVATE brickfmt TBB::tbb)
# convert(path): brick-convert's importers (open_volume) and its privacy filter (what may identify a
# patient is withheld, as the tool does), in a module of its own so that `import brickfmt` does not
# load HDF5, netCDF, OpenImageIO and GDCM; brickfmt/_convert.py imports it on the first convert(path).
pybind11_add_module(_importers MODULE NO_EXTRAS ${src}/py_import.cpp ${shared_sources}
  ${PROJECT_SOURCE_DIR}/tools/converter/metadata_privacy.cpp)
target_link_libraries(_importers PRIVATE brickfmt brick_importers)
foreach(m _brickfmt _importers)
  target_compile_options(${m} PRIVATE ${BRICKFMT_WARNINGS})
  set_target_properties(${m} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/brickfmt)
endforeach()

# The pure-Python files next to the module in the build tree.
file(GLOB BRICKFMT_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/brickfmt/*.py)
set(copied "")
foreach(f IN LISTS BRICKFMT_PY_FILES)
  get_filename_component(name ${f} NAME)
  set(dst ${CMAKE_CURRENT_BINARY_DIR}/brickfmt/${name})
  add_custom_command(OUTPUT ${dst} COMMAND ${CMAKE_COMMAND} -E copy ${f} ${dst} DEPENDS ${f} VERBATIM)
  list(APPEND copied ${dst})
endforeach()
add_custom_target(brickfmt_python ALL DEPENDS ${copied} _brickfmt _importers)

# Installed where that interpreter looks: Debian's python3 searches
# /usr/local/lib/python3.X/dist-packages, so the default prefix needs nothing more; under
# another prefix P: PYTHONPATH=P/lib/python3.X/dist-packages (the path is relative to
# the prefix, also for `cmake --install --prefix P`).
set(BRICKFMT_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the brickfmt package (relative to the prefix)")
file(RELATIVE_PATH rpath_up "/${BRICKFMT_PYTHON_INSTALL_DIR}/brickfmt" "/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(_brickfmt _importers PROPERTIES INSTALL_RPATH "$ORIGIN/${rpath_up}")
install(TARGETS _brickfmt _importers LIBRARY DESTINATION ${BRICKFMT_PYTHON_INSTALL_DIR}/brickfmt)
install(FILES ${BRICKFMT_PY_FILES} DESTINATION ${BRICKFMT_PYTHON_INSTALL_DIR}/brickfmt)

# The pytest suite, one ctest per file (so ctest -j runs them side by side).
if(BRICKFMT_BUILD_TESTS)
  file(GLOB BRICKFMT_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t IN LISTS BRICKFMT_PY_TESTS)
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python_${name} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
    set_tests_properties(python_${name} PROPERTIES ENVIRONMENT
      "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;BRICK_INSPECT=$<TARGET_FILE:brick-inspect>;BRICK_CONVERT=$<TARGET_FILE:brick-convert>;BRICK_CAPTURE_TOOL=$<TARGET_FILE:brick-capture>")
  endforeach()
endif()
