# The format library, grouped by room (docs/ARCHITECTURE.md): core/, codec/, format/,
# io/, builder/, cache/, render/. Every source is compiled once, into brickfmt_objects
# (hidden visibility: only what the public headers mark BRICKFMT_API is exported);
# two libraries are made of those objects and the layout room's:
#   brickfmt           the shared library users and the tools link (installed, exported);
#   brickfmt_internal  a static copy whose include path also holds src/, for the tests
#                      of internals. A binary links one of the two, never both (the same
#                      code twice in one process would break the one-definition rule).
file(GLOB_RECURSE BRICKFMT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
set(BRICKFMT_CODEC_LIBS PkgConfig::LZ4 PkgConfig::ZSTD BZip2::BZip2 ${ZFP_LIBRARY} TBB::tbb Threads::Threads)

add_library(brickfmt_objects OBJECT ${BRICKFMT_SOURCES})
target_include_directories(brickfmt_objects
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${XXHASH_INCLUDE_DIRS} ${ZFP_INCLUDE_DIR})
target_link_libraries(brickfmt_objects PRIVATE ${BRICKFMT_CODEC_LIBS})
target_compile_options(brickfmt_objects PRIVATE ${BRICKFMT_WARNINGS})
target_compile_definitions(brickfmt_objects PRIVATE BRICKFMT_VERSION_STRING="${PROJECT_VERSION}")
set_target_properties(brickfmt_objects PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_library(brickfmt SHARED $<TARGET_OBJECTS:brickfmt_objects> $<TARGET_OBJECTS:brickfmt_layout>)
add_library(brickfmt::brickfmt ALIAS brickfmt)
target_include_directories(brickfmt
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(brickfmt PRIVATE ${BRICKFMT_CODEC_LIBS})
# Exports: what BRICKFMT_API marks, and nothing of the standard library's templates (brickfmt.map).
target_link_options(brickfmt PRIVATE "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/brickfmt.map")
set_target_properties(brickfmt PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                          LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/brickfmt.map)
install(TARGETS brickfmt EXPORT brickfmtTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_library(brickfmt_internal STATIC $<TARGET_OBJECTS:brickfmt_objects> $<TARGET_OBJECTS:brickfmt_layout>)
target_include_directories(brickfmt_internal
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src ${XXHASH_INCLUDE_DIRS} ${ZFP_INCLUDE_DIR})
target_link_libraries(brickfmt_internal PUBLIC ${BRICKFMT_CODEC_LIBS})
