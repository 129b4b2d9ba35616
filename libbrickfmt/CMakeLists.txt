# The format library: one target, sources grouped by concern (format/, codec/, build/, io/).
file(GLOB_RECURSE BRICKFMT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(brickfmt SHARED ${BRICKFMT_SOURCES})
add_library(brickfmt::brickfmt ALIAS brickfmt)
target_include_directories(brickfmt
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The layout API is public: the whole archive goes into the shared library.
target_link_libraries(brickfmt PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,brickfmt_layout>" PkgConfig::LZ4 PkgConfig::ZSTD BZip2::BZip2 ${ZFP_LIBRARY} TBB::tbb Threads::Threads)
target_include_directories(brickfmt PRIVATE ${XXHASH_INCLUDE_DIRS} ${ZFP_INCLUDE_DIR})
target_compile_options(brickfmt PRIVATE ${BRICKFMT_WARNINGS})
target_compile_definitions(brickfmt PRIVATE BRICKFMT_VERSION_STRING="${PROJECT_VERSION}")
set_target_properties(brickfmt PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
install(TARGETS brickfmt EXPORT brickfmtTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
