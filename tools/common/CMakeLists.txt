# Small helpers shared by the command-line tools: sizes, progress, exit codes,
# the options every tool has, atomic output files.
file(GLOB BRICK_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(brick_cli STATIC ${BRICK_CLI_SOURCES})
target_include_directories(brick_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_cli PUBLIC brickfmt CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(brick_cli PRIVATE ${BRICKFMT_WARNINGS})
