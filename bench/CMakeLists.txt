# The micro-benchmarks (Google Benchmark): the public API only, like any program that links the library.
find_package(benchmark QUIET)
file(GLOB BRICKFMT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(benchmark_FOUND AND BRICKFMT_BENCH_SOURCES)
  add_executable(brickfmt_bench ${BRICKFMT_BENCH_SOURCES})
  target_link_libraries(brickfmt_bench PRIVATE brickfmt brick_importers benchmark::benchmark)
endif()
