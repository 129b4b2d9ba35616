find_package(GTest REQUIRED)
include(GoogleTest)

# The ThreadSanitizer build (scripts/test.sh: build-tsan) runs the tests of the
# concurrent parts only: the cache, the rebricker, the pool, the builder, and the stress test.
if(BRICKFMT_TSAN)
  add_executable(brickfmt_tsan_tests unit/concurrency_stress_test.cpp unit/rebrick_test.cpp unit/ray_guidance_test.cpp
                                     unit/build_roundtrip_test.cpp tsan/tsan_suppressions.cpp)
  # The round-trip test's reference means are exact rationals (support/exact_mean_reference.hpp).
  pkg_check_modules(GMP_MPFR REQUIRED IMPORTED_TARGET gmpxx mpfr)
  target_link_libraries(brickfmt_tsan_tests PRIVATE brickfmt GTest::gtest GTest::gtest_main Threads::Threads
                                                    PkgConfig::GMP_MPFR)
  target_include_directories(brickfmt_tsan_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_options(brickfmt_tsan_tests PRIVATE ${BRICKFMT_WARNINGS})
  gtest_discover_tests(brickfmt_tsan_tests DISCOVERY_TIMEOUT 120)
  return()
endif()

# Two test binaries, so that no binary holds the library twice (docs/ARCHITECTURE.md):
#   brickfmt_tests           the public API, through the shared library, with the tools'
#                            libraries (importers, renderer, bench, converter) it is checked with;
#   brickfmt_internal_tests  codecs, filters and lossy transforms through their internal
#                            headers, and the streaming writer's settings, step patterns and
#                            JSON text, linked against the static brickfmt_internal only.
file(GLOB BRICKFMT_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(brickfmt_tests ${BRICKFMT_UNIT_TESTS})
# The spec reader (unit/spec_reader_test.cpp) decodes payloads itself, straight from the codec libraries (zfp included).
target_link_libraries(brickfmt_tests PRIVATE brickfmt brick_importers GTest::gtest GTest::gtest_main ZLIB::ZLIB TBB::tbb
  Threads::Threads PkgConfig::LZ4 PkgConfig::ZSTD BZip2::BZip2 ${ZFP_LIBRARY} ${CMAKE_DL_LIBS})
# The netCDF, HDF5 and image-stack tests write their fixtures with the real libraries.
target_link_libraries(brickfmt_tests PRIVATE PkgConfig::NETCDF hdf5::hdf5 OpenImageIO::OpenImageIO)
# The DICOM tests write their series with GDCM, and check brick-convert's privacy filter on them.
find_package(GDCM REQUIRED)
target_link_libraries(brickfmt_tests PRIVATE gdcmMSFF gdcmDSED gdcmCommon)
# The exact-mean reference (support/exact_mean_reference.hpp): GMP rationals, MPFR's rounding;
# the spec reader's float means and the round-trip reference use it.
pkg_check_modules(GMP_MPFR REQUIRED IMPORTED_TARGET gmpxx mpfr)
target_link_libraries(brickfmt_tests PRIVATE PkgConfig::GMP_MPFR)
# The renderer tests render through brick-view's library; the converter's parse step and
# privacy filter come from brick-convert's.
target_link_libraries(brickfmt_tests PRIVATE brick_render brick_bench_core brick_convert_core)
# The capture interposer's pure parts (tools/capture): configuration and reordering.
target_link_libraries(brickfmt_tests PRIVATE brick_capture_core)
target_include_directories(brickfmt_tests PRIVATE ${XXHASH_INCLUDE_DIRS} ${ZFP_INCLUDE_DIR}
                           ${CMAKE_CURRENT_SOURCE_DIR}/support ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(brickfmt_tests PRIVATE ${BRICKFMT_WARNINGS})
gtest_discover_tests(brickfmt_tests DISCOVERY_TIMEOUT 60)

file(GLOB BRICKFMT_INTERNAL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/internal/*.cpp)
add_executable(brickfmt_internal_tests ${BRICKFMT_INTERNAL_TESTS})
# (nlohmann's JSON reader cross-checks the series manifest's own, internal/stream_writer_test.cpp.)
target_link_libraries(brickfmt_internal_tests PRIVATE brickfmt_internal GTest::gtest GTest::gtest_main ${CMAKE_DL_LIBS}
                                                      nlohmann_json::nlohmann_json)
# Exact float means (internal/exact_mean_test.cpp): the cascade's kernels and brick-inspect
# --check-levels' own exact mean, both against the GMP/MPFR reference.
target_link_libraries(brickfmt_internal_tests PRIVATE PkgConfig::GMP_MPFR brick_inspect_exact_mean)
target_include_directories(brickfmt_internal_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_options(brickfmt_internal_tests PRIVATE ${BRICKFMT_WARNINGS})
# The golden files (tests/golden, internal/golden_test.cpp: damaged copies re-checksummed
# with the library's own hash) and the spec they are checked against.
target_compile_definitions(brickfmt_internal_tests PRIVATE BRICKFMT_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
                                                           BRICKFMT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(brickfmt_internal_tests DISCOVERY_TIMEOUT 60)

# The installed package works for a separate project (find_package + link).
# (Not in sanitizer builds: the consumer is built without the sanitizer runtime.)
if(NOT BRICKFMT_SANITIZE)
  add_test(NAME install_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.sh ${CMAKE_BINARY_DIR})
endif()
# Allocation failures inside the library come back as kOutOfMemory (a test binary of
# its own: it replaces the global operator new to make allocations fail on demand).
add_executable(brickfmt_oom_tests oom/allocation_failure_test.cpp)
target_link_libraries(brickfmt_oom_tests PRIVATE brickfmt GTest::gtest GTest::gtest_main)
target_include_directories(brickfmt_oom_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_options(brickfmt_oom_tests PRIVATE ${BRICKFMT_WARNINGS})
gtest_discover_tests(brickfmt_oom_tests DISCOVERY_TIMEOUT 60)

# Faults: full disks, EIO, short reads, a truncated input, SIGINT/SIGKILL (tools as a user
# runs them, with an LD_PRELOAD fault injector; not in sanitizer builds, whose runtime
# must come first in the preload list).
if(NOT BRICKFMT_SANITIZE)
  add_library(brickfmt_fault_inject MODULE faults/fault_inject.c)
  target_link_libraries(brickfmt_fault_inject PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
  add_test(NAME fault_injection COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/faults/fault_test.sh
           $<TARGET_FILE:brick-convert> $<TARGET_FILE:brick-inspect> $<TARGET_FILE:brickfmt_fault_inject>)
  set_tests_properties(fault_injection PROPERTIES TIMEOUT 600)
endif()

# The tools as a user runs them: conversions, errors, exit codes, no partial files.
add_test(NAME cli_tools COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh
         $<TARGET_FILE:brick-convert> $<TARGET_FILE:brick-inspect> $<TARGET_FILE:brick-rebrick>
         $<TARGET_FILE:brick-view> $<TARGET_FILE:brick-bench>)
# Their command lines: the common options, usage errors before any file is opened or built.
add_test(NAME cli_usage COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_usage_test.sh
         $<TARGET_FILE:brick-convert> $<TARGET_FILE:brick-inspect> $<TARGET_FILE:brick-rebrick>
         $<TARGET_FILE:brick-view> $<TARGET_FILE:brick-bench>)
# The layering (docs/ARCHITECTURE.md): which room may include what, tests compile no tool
# source and reach internals only through brickfmt_internal.
add_test(NAME layering_includes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.sh ${PROJECT_SOURCE_DIR})
# What the shared library exports: the public API only, under a ceiling (of the release
# library; a sanitizer build adds its runtime's hooks).
if(NOT BRICKFMT_SANITIZE)
  add_test(NAME exported_symbols COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_exports.sh $<TARGET_FILE:brickfmt>)
endif()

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
