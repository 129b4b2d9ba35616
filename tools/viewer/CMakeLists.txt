# brick-view and the renderer library it is made of (brick-bench renders through it too).
if(NOT TARGET OpenImageIO::OpenImageIO)  # found (and trimmed) by converter/
  find_package(OpenImageIO REQUIRED)
endif()
add_library(brick_render STATIC camera.cpp transfer_function.cpp raycaster.cpp render_session.cpp image_io.cpp
            volume_setup.cpp stats_json.cpp)
target_include_directories(brick_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_render PUBLIC brickfmt brick_cli TBB::tbb nlohmann_json::nlohmann_json
                      PRIVATE OpenImageIO::OpenImageIO)
target_compile_options(brick_render PRIVATE ${BRICKFMT_WARNINGS})

# The rendering options brick-view and brick-bench share (--size, --tf, --pool, --steady-frames).
add_library(brick_render_cli STATIC render_cli.cpp)
target_link_libraries(brick_render_cli PUBLIC brick_render brick_cli CLI11::CLI11)
target_compile_options(brick_render_cli PRIVATE ${BRICKFMT_WARNINGS})

add_executable(brick-view main.cpp view_options.cpp series_frames.cpp)
target_link_libraries(brick-view PRIVATE brick_render_cli brick_render brick_cli brickfmt CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_compile_options(brick-view PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brick-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
