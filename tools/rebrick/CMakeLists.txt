add_executable(brick-rebrick main.cpp rebrick_options.cpp)
target_link_libraries(brick-rebrick PRIVATE brick_cli brickfmt CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(brick-rebrick PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brick-rebrick RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
