find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB BRICKFMT_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(brickfmt_tests ${BRICKFMT_UNIT_TESTS})
target_link_libraries(brickfmt_tests PRIVATE brickfmt brick_importers brickfmt_layout GTest::gtest GTest::gtest_main TBB::tbb Threads::Threads)
target_include_directories(brickfmt_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support ${PROJECT_SOURCE_DIR}/libbrickfmt/src ${PROJECT_SOURCE_DIR}/tools/converter ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(brickfmt_tests PRIVATE ${BRICKFMT_WARNINGS})
gtest_discover_tests(brickfmt_tests DISCOVERY_TIMEOUT 60)
