# Importers: one file (or, for DICOM and netCDF, one folder) each behind
# VolumeInput, collected into one static library that brick-convert and the tests link.
file(GLOB_RECURSE BRICK_IMPORTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/importers/*.cpp)
add_library(brick_importers STATIC ${BRICK_IMPORTER_SOURCES})
target_include_directories(brick_importers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/importers)
target_link_libraries(brick_importers PUBLIC brickfmt PRIVATE ZLIB::ZLIB)
# Scientific and image formats, read through their reference libraries.
find_package(HDF5 REQUIRED COMPONENTS C)
pkg_check_modules(NETCDF REQUIRED IMPORTED_TARGET GLOBAL netcdf)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO config names /usr/include/opencv4 even when OpenCV is
# not installed, which CMake rejects; keep only the include directories that exist.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(oiio_dirs OpenImageIO::OpenImageIO ${prop})
  if(oiio_dirs)
    set(oiio_kept "")
    foreach(d IN LISTS oiio_dirs)
      if(EXISTS "${d}" OR d MATCHES "^\\$<")
        list(APPEND oiio_kept "${d}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${oiio_kept}")
  endif()
endforeach()
# Global, so the tests can write their fixtures with the same libraries.
set_target_properties(hdf5::hdf5 OpenImageIO::OpenImageIO PROPERTIES IMPORTED_GLOBAL TRUE)
target_link_libraries(brick_importers PRIVATE hdf5::hdf5 PkgConfig::NETCDF OpenImageIO::OpenImageIO)
# DICOM series through GDCM (Debian libgdcm-dev): headers, and the codecs of
# the compressed transfer syntaxes (JPEG, JPEG-LS, JPEG 2000, RLE).
find_package(GDCM REQUIRED)
target_link_libraries(brick_importers PRIVATE gdcmMSFF gdcmDSED gdcmCommon)
target_compile_options(brick_importers PRIVATE ${BRICKFMT_WARNINGS})

# brick-convert: everything but main() in a library of its own (parse the command line,
# run it, the privacy filter), which the tests link to check the parse and the filter.
add_library(brick_convert_core STATIC convert_parse.cpp convert_run.cpp metadata_privacy.cpp)
target_include_directories(brick_convert_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_convert_core PUBLIC brick_importers brick_cli brickfmt PRIVATE CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_compile_options(brick_convert_core PRIVATE ${BRICKFMT_WARNINGS})

add_executable(brick-convert main.cpp)
target_link_libraries(brick-convert PRIVATE brick_convert_core)
target_compile_options(brick-convert PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brick-convert RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
