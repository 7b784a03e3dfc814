# A program that uses phongcl the way docs/api.md says, against the installed tree.
cmake_minimum_required(VERSION 3.20)
project(phongcl_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(phongcl CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE phongcl::phongcl)
