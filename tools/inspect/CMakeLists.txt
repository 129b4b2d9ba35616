# --check-levels' exact float mean (inspect_exact_mean.hpp, header only): exact footprint sums
# beyond __int128 in GMP. A library of its own, so that the tests check it against their
# reference without compiling a tool source.
pkg_check_modules(GMPXX REQUIRED IMPORTED_TARGET gmpxx)
add_library(brick_inspect_exact_mean INTERFACE)
target_include_directories(brick_inspect_exact_mean INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_inspect_exact_mean INTERFACE PkgConfig::GMPXX)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  file(GLOB BRICK_INSPECT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_executable(brick-inspect ${BRICK_INSPECT_SOURCES})
  target_link_libraries(brick-inspect PRIVATE brick_cli brickfmt CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_link_libraries(brick-inspect PRIVATE brick_inspect_exact_mean)
  target_compile_options(brick-inspect PRIVATE ${BRICKFMT_WARNINGS})
  install(TARGETS brick-inspect RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
