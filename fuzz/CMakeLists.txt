# libFuzzer targets: one file each (fuzz_NAME.cpp) and one line each below.
# Built only with -DBRICKFMT_FUZZ=ON by Clang, in a build tree of their own
# (scripts/fuzz.sh configures build-fuzz). A line names the target, the seed kind
# fuzz_seeds writes for it (make_seeds.cpp) and the largest input libFuzzer makes;
# scripts/fuzz.sh reads these lines (--list prints the names).
# The targets call internals (the index decoder, each codec), so they link the static
# brickfmt_internal, whose include path holds libbrickfmt/src (docs/ARCHITECTURE.md).
add_library(brickfmt_fuzz_support INTERFACE)
target_include_directories(brickfmt_fuzz_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brickfmt_fuzz_support INTERFACE brickfmt_internal TBB::tbb)

# The importer targets link brick_importers, and through it the shared libbrickfmt: a
# binary links one of the two libraries, never both (docs/ARCHITECTURE.md), so they see
# only the public API and fuzz_checks.hpp, and carry the test binaries' list of leaks
# inside the third-party libraries (HDF5, NetCDF-C, OpenImageIO, libpng), which they
# drive into their error paths on every input.
add_library(brickfmt_fuzz_checks INTERFACE)
target_include_directories(brickfmt_fuzz_checks INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# LIBS: what else the target links (an importer target: brick_importers, which needs the
# fuzz build configured with -DBRICKFMT_BUILD_TOOLS=ON); a target with LIBS links them
# instead of brickfmt_internal.
function(brickfmt_fuzz_target name)
  cmake_parse_arguments(F "" "SEEDS;MAX_LEN" "LIBS" ${ARGN})
  if(F_LIBS)
    foreach(lib IN LISTS F_LIBS)
      if(NOT TARGET ${lib})
        message(FATAL_ERROR "fuzz target ${name} links ${lib}: configure with -DBRICKFMT_BUILD_TOOLS=ON (scripts/fuzz.sh does)")
      endif()
    endforeach()
    add_executable(fuzz_${name} fuzz_${name}.cpp ${PROJECT_SOURCE_DIR}/tests/unit/sanitizer_suppressions.cpp)
    target_link_libraries(fuzz_${name} PRIVATE brickfmt_fuzz_checks ${F_LIBS})
  else()
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE brickfmt_fuzz_support)
  endif()
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(fuzz_${name} PRIVATE ${BRICKFMT_WARNINGS})
endfunction()

brickfmt_fuzz_target(reader          SEEDS files     MAX_LEN 65536)
brickfmt_fuzz_target(views           SEEDS files     MAX_LEN 65536)
brickfmt_fuzz_target(index           SEEDS index     MAX_LEN 65536)
brickfmt_fuzz_target(codec_lz4       SEEDS lz4       MAX_LEN 16384)
brickfmt_fuzz_target(codec_lz4hc     SEEDS lz4hc     MAX_LEN 16384)
brickfmt_fuzz_target(codec_zstd      SEEDS zstd      MAX_LEN 16384)
brickfmt_fuzz_target(codec_bzip2     SEEDS bzip2     MAX_LEN 16384)
brickfmt_fuzz_target(codec_zfp       SEEDS zfp       MAX_LEN 16384)
brickfmt_fuzz_target(codec_quantized SEEDS quantized MAX_LEN 16384)
brickfmt_fuzz_target(codec_shuffle   SEEDS shuffle   MAX_LEN 4096)
# Each importer's header parse and slab reads, from memory (seeds: fuzz/seeds/KIND, files
# in the repository; the imagestack target reads one multi-page TIFF).
brickfmt_fuzz_target(import_nrrd       SEEDS nrrd       MAX_LEN 16384 LIBS brick_importers)
brickfmt_fuzz_target(import_metaimage  SEEDS metaimage  MAX_LEN 16384 LIBS brick_importers)
brickfmt_fuzz_target(import_nifti      SEEDS nifti      MAX_LEN 16384 LIBS brick_importers)
brickfmt_fuzz_target(import_netcdf     SEEDS netcdf     MAX_LEN 65536 LIBS brick_importers)
brickfmt_fuzz_target(import_hdf5       SEEDS hdf5       MAX_LEN 65536 LIBS brick_importers)
brickfmt_fuzz_target(import_dicom      SEEDS dicom      MAX_LEN 16384 LIBS brick_importers)
brickfmt_fuzz_target(import_imagestack SEEDS imagestack MAX_LEN 65536 LIBS brick_importers)
brickfmt_fuzz_target(import_raw        SEEDS raw        MAX_LEN 4096  LIBS brick_importers)

# The seed corpora from the library's own files and tests/golden.
add_executable(fuzz_seeds make_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE brickfmt_fuzz_support)
target_compile_options(fuzz_seeds PRIVATE ${BRICKFMT_WARNINGS})
