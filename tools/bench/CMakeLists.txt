# brick-bench: the measurement tool, and the library of its pieces (the unit tests link it).
add_library(brick_bench_core STATIC bench_metrics.cpp bench_build.cpp bench_render.cpp bench_read.cpp bench_plot.cpp
            bench_results.cpp bench_charts.cpp bench_sweep.cpp bench_options.cpp bench_run.cpp)
target_include_directories(brick_bench_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_bench_core PUBLIC brick_render_cli brick_render brick_importers brick_cli brickfmt
                      nlohmann_json::nlohmann_json TBB::tbb PRIVATE OpenImageIO::OpenImageIO)
target_compile_options(brick_bench_core PRIVATE ${BRICKFMT_WARNINGS})

add_executable(brick-bench main.cpp)
target_link_libraries(brick-bench PRIVATE brick_bench_core brick_cli brickfmt CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(brick-bench PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brick-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
