# libbrick_capture.so (LD_PRELOAD interposer) and brick-capture (its launcher): an unmodified
# program's raw dumps become .brick files as it writes them, through brickfmt/stream.h.
# The pure parts (BRICK_CAPTURE parsing, reordering), shared with the launcher and the tests.
add_library(brick_capture_core STATIC capture_config.cpp reorder_buffer.cpp)
target_include_directories(brick_capture_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_capture_core PUBLIC brickfmt)
target_compile_options(brick_capture_core PRIVATE ${BRICKFMT_WARNINGS})
set_target_properties(brick_capture_core PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the .so

add_library(brick_capture SHARED interpose.cpp capture_stdio.cpp capture_runtime.cpp capture_log.cpp)
target_link_libraries(brick_capture PRIVATE brick_capture_core brickfmt ${CMAKE_DL_LIBS} Threads::Threads)
# The interposer defines open, write, ...: no fortified inline wrappers around them here.
target_compile_options(brick_capture PRIVATE ${BRICKFMT_WARNINGS} -U_FORTIFY_SOURCE)
set_target_properties(brick_capture PROPERTIES OUTPUT_NAME brick_capture INSTALL_RPATH "$ORIGIN")
install(TARGETS brick_capture LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

add_executable(brick-capture brick_capture_main.cpp elf_check.cpp)
target_link_libraries(brick-capture PRIVATE brick_capture_core brickfmt)
# Where an installed brick-capture finds the interposer: ../LIBDIR beside its bin/.
target_compile_definitions(brick-capture PRIVATE BRICK_CAPTURE_LIBDIR="${CMAKE_INSTALL_LIBDIR}")
target_compile_options(brick-capture PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brick-capture RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
