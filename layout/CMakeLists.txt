add_library(brickfmt_layout STATIC
  curve_names.cpp
  scanline_order.cpp
  morton_order.cpp
  hilbert_order.cpp
  random_order.cpp
  brick_order.cpp)
target_include_directories(brickfmt_layout PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/libbrickfmt/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(brickfmt_layout PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brickfmt_layout EXPORT brickfmtTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
