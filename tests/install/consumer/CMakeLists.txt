# A separate project that uses the installed package, exactly as a user would.
cmake_minimum_required(VERSION 3.25)
project(brickfmt_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(brickfmt 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer brickfmt::brickfmt)
