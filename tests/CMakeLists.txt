find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB BRICKFMT_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(brickfmt_tests ${BRICKFMT_UNIT_TESTS})
# The spec reader (unit/spec_reader_test.cpp) decodes payloads itself, straight from the codec libraries (zfp included).
target_link_libraries(brickfmt_tests PRIVATE brickfmt brick_importers brickfmt_layout GTest::gtest GTest::gtest_main ZLIB::ZLIB TBB::tbb Threads::Threads
  PkgConfig::LZ4 PkgConfig::ZSTD BZip2::BZip2 ${ZFP_LIBRARY})
# The netCDF, HDF5 and image-stack tests write their fixtures with the real libraries.
target_link_libraries(brickfmt_tests PRIVATE PkgConfig::NETCDF hdf5::hdf5 OpenImageIO::OpenImageIO)
# The DICOM tests write their series with GDCM, and check brick-convert's privacy filter on them.
find_package(GDCM REQUIRED)
target_link_libraries(brickfmt_tests PRIVATE gdcmMSFF gdcmDSED gdcmCommon)
# The renderer tests render through brick-view's library.
target_link_libraries(brickfmt_tests PRIVATE brick_render brick_bench_core)
target_sources(brickfmt_tests PRIVATE ${PROJECT_SOURCE_DIR}/tools/converter/metadata_privacy.cpp)
# The capture interposer's pure parts (tools/capture): configuration and reordering.
target_link_libraries(brickfmt_tests PRIVATE brick_capture_core)
target_include_directories(brickfmt_tests PRIVATE ${XXHASH_INCLUDE_DIRS} ${ZFP_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/support ${PROJECT_SOURCE_DIR}/libbrickfmt/src ${PROJECT_SOURCE_DIR}/tools/converter ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(brickfmt_tests PRIVATE ${BRICKFMT_WARNINGS})
gtest_discover_tests(brickfmt_tests DISCOVERY_TIMEOUT 60)

# The installed package works for a separate project (find_package + link).
# (Not in sanitizer builds: the consumer is built without the sanitizer runtime.)
if(NOT BRICKFMT_SANITIZE)
  add_test(NAME install_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.sh ${CMAKE_BINARY_DIR})
endif()
# The tools as a user runs them: conversions, errors, exit codes, no partial files.
add_test(NAME cli_tools COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh
         $<TARGET_FILE:brick-convert> $<TARGET_FILE:brick-inspect> $<TARGET_FILE:brick-rebrick>
         $<TARGET_FILE:brick-view> $<TARGET_FILE:brick-bench>)

# brick-serve and brick-export (tools/serve, tools/export).
add_subdirectory(serve)

# The JavaScript reader (web/reader) against these tools, with Node's own test runner; its
# npm packages come from scripts/setup.sh (setup_node.sh). Not in sanitizer builds: it
# checks the JavaScript, against the Release tools.
if(NOT BRICKFMT_SANITIZE)
  file(GLOB BRICKFMT_JS_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/reader/test/*.test.js)
  find_program(BRICKFMT_NODE node)
  if(BRICKFMT_NODE)
    add_test(NAME js_reader COMMAND ${BRICKFMT_NODE} --test ${BRICKFMT_JS_TESTS}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web/reader)
  else()
    add_test(NAME js_reader COMMAND ${CMAKE_COMMAND} -E false)
    message(WARNING "node not found: the js_reader test fails until scripts/setup.sh has installed Node.js")
  endif()
  set_tests_properties(js_reader PROPERTIES TIMEOUT 900 ENVIRONMENT
    "BRICK_CONVERT=$<TARGET_FILE:brick-convert>;BRICK_INSPECT=$<TARGET_FILE:brick-inspect>;BRICK_SERVE=$<TARGET_FILE:brick-serve>")
  # The WebGL2 viewer (web/viewer) in headless Chromium with software WebGL, against
  # brick-view --reference; its page from brick-serve --web. Both cores: SwiftShader renders on them.
  file(GLOB BRICKFMT_VIEWER_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/viewer/test/*.test.js)
  if(BRICKFMT_NODE)
    add_test(NAME js_viewer COMMAND ${BRICKFMT_NODE} --test ${BRICKFMT_VIEWER_TESTS}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web/viewer)
  else()
    add_test(NAME js_viewer COMMAND ${CMAKE_COMMAND} -E false)
  endif()
  set_tests_properties(js_viewer PROPERTIES TIMEOUT 900 PROCESSORS 2 ENVIRONMENT
    "BRICK_CONVERT=$<TARGET_FILE:brick-convert>;BRICK_VIEW=$<TARGET_FILE:brick-view>;BRICK_SERVE=$<TARGET_FILE:brick-serve>")
endif()

# In-situ output: the streaming writer and the capture interposer (tests/insitu).
add_subdirectory(insitu)
