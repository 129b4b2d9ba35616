# The layout room: space-filling brick orders, pure functions of the grid. It depends on
# nothing but its own public header (brickfmt/layout.hpp); its objects go into both
# libraries made in libbrickfmt/ (the shared one exports make_brick_order and friends).
add_library(brickfmt_layout OBJECT
  curve_names.cpp
  scanline_order.cpp
  morton_order.cpp
  hilbert_order.cpp
  random_order.cpp
  brick_order.cpp)
target_include_directories(brickfmt_layout PRIVATE ${PROJECT_SOURCE_DIR}/libbrickfmt/include)
target_compile_options(brickfmt_layout PRIVATE ${BRICKFMT_WARNINGS})
set_target_properties(brickfmt_layout PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
