cmake_minimum_required(VERSION 3.25)
project(brickfmt VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 compiles a C probe

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BRICKFMT_BUILD_TESTS "Build the tests" ON)
option(BRICKFMT_BUILD_BENCH "Build the benchmarks" ON)
option(BRICKFMT_BUILD_TOOLS "Build the command-line tools (tools/)" ON)
option(BRICKFMT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(BRICKFMT_TSAN "Build with ThreadSanitizer (scripts/test.sh: build-tsan)" OFF)
option(BRICKFMT_FUZZ "Build the libFuzzer targets in fuzz/ with ASan + UBSan (Clang; scripts/fuzz.sh)" OFF)
option(BRICKFMT_FUZZ_COVERAGE "With BRICKFMT_FUZZ: line coverage instead of sanitizers (bench/fuzz_campaign.sh)" OFF)

if(BRICKFMT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(BRICKFMT_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(BRICKFMT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BRICKFMT_FUZZ needs Clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  # Every library object carries libFuzzer's coverage counters; the fuzz targets link libFuzzer itself.
  if(BRICKFMT_FUZZ_COVERAGE)
    add_compile_options(-fsanitize=fuzzer-no-link -fprofile-instr-generate -fcoverage-mapping -g)
    add_link_options(-fprofile-instr-generate)
  else()
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                        -fno-omit-frame-pointer -g)
    add_link_options(-fsanitize=address,undefined)
  endif()
endif()

include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
find_package(BZip2 REQUIRED)
# zfp (Debian libzfp-dev ships no pkg-config file; its CMake package needs OpenMP): the plain library.
find_path(ZFP_INCLUDE_DIR zfp.h REQUIRED)
find_library(ZFP_LIBRARY zfp REQUIRED)
find_package(ZLIB REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(BRICKFMT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wno-missing-field-initializers -Wno-restrict)  # -Wrestrict: GCC 12 false positives in std::string (PR 105329)
else()  # Clang (the fuzz build): the same set where it has one
  set(BRICKFMT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow-uncaptured-local -Wno-missing-field-initializers)
endif()

add_subdirectory(layout)
add_subdirectory(libbrickfmt)
if(BRICKFMT_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(BRICKFMT_FUZZ)
  add_subdirectory(fuzz)
endif()
if(BRICKFMT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BRICKFMT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Exported package: find_package(brickfmt) + target_link_libraries(x brickfmt::brickfmt).
include(CMakePackageConfigHelpers)
install(EXPORT brickfmtTargets NAMESPACE brickfmt:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/brickfmt)
configure_package_config_file(cmake/brickfmtConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/brickfmtConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/brickfmt)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/brickfmtConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/brickfmtConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/brickfmtConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/brickfmt)
install(DIRECTORY libbrickfmt/include/brickfmt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
