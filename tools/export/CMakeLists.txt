# brick-export: the web views of brick-serve (tools/serve/views) written as static trees.
add_executable(brick-export main.cpp export_writer.cpp)
target_link_libraries(brick-export PRIVATE brick_web_views brick_cli brickfmt CLI11::CLI11 TBB::tbb)
target_include_directories(brick-export PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(brick-export PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brick-export RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
