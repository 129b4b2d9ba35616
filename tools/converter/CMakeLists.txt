# Importers: one file each behind VolumeInput, collected into one static library
# that brick-convert and the tests link.
file(GLOB BRICK_IMPORTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/importers/*.cpp)
add_library(brick_importers STATIC ${BRICK_IMPORTER_SOURCES})
target_include_directories(brick_importers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_importers PUBLIC brickfmt PRIVATE ZLIB::ZLIB)
target_compile_options(brick_importers PRIVATE ${BRICKFMT_WARNINGS})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  file(GLOB BRICK_CONVERT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_executable(brick-convert ${BRICK_CONVERT_SOURCES})
  target_link_libraries(brick-convert PRIVATE brick_importers brick_cli brickfmt CLI11::CLI11)
  target_compile_options(brick-convert PRIVATE ${BRICKFMT_WARNINGS})
  install(TARGETS brick-convert RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
