# A project that uses an installed tsph (ctest install.find_package): find_package, one target.
cmake_minimum_required(VERSION 3.20)
project(tsph_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(tsph REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tsph::engine)
