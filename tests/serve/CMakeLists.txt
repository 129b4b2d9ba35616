# brick-serve and brick-export: the HTTP semantics and views (unit), the HTTP
# contract against a live loopback server (C++), and the views read by other
# people's readers — zarr-python, and a precomputed reader written from
# Neuroglancer's spec (Python, Debian's /usr/bin/python3).
add_executable(brick_serve_tests serve_semantics_test.cpp serve_http_test.cpp)
target_link_libraries(brick_serve_tests PRIVATE brick_serve_core brickfmt GTest::gtest GTest::gtest_main ZLIB::ZLIB Threads::Threads)
target_include_directories(brick_serve_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_options(brick_serve_tests PRIVATE ${BRICKFMT_WARNINGS})
gtest_discover_tests(brick_serve_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS serve)

add_test(NAME serve_python_readers
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_reader_checks.py
                 --convert $<TARGET_FILE:brick-convert> --inspect $<TARGET_FILE:brick-inspect>
                 --serve $<TARGET_FILE:brick-serve> --export $<TARGET_FILE:brick-export>)
set_tests_properties(serve_python_readers PROPERTIES TIMEOUT 900 LABELS serve)
