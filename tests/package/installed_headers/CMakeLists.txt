# Outside project of check_installed_package.sh: all_headers.cpp (written by the script)
# includes every installed header; private_header must not build.
cmake_minimum_required(VERSION 3.22)
project(dstmd_installed_headers LANGUAGES CXX)
find_package(dstmd 0.1 REQUIRED)
# The version file: 0.x accepts the same minor version only.
find_package(dstmd 0.2 QUIET)
if(dstmd_FOUND)
  message(FATAL_ERROR "find_package(dstmd 0.2) accepted dstmd ${dstmd_VERSION}")
endif()
find_package(dstmd 0.1 REQUIRED)
add_executable(all_headers all_headers.cpp)
target_link_libraries(all_headers PRIVATE dstmd::dstmd)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/private_header.cpp
     "#include <neighbour/small_sort.hpp>\nint main() { return 0; }\n")
add_executable(private_header EXCLUDE_FROM_ALL ${CMAKE_CURRENT_BINARY_DIR}/private_header.cpp)
target_link_libraries(private_header PRIVATE dstmd::dstmd)
