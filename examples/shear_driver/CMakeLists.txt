# An outside project using an installed dstmd (../README.md):
#   cmake -S examples/shear_driver -B build-example -DCMAKE_PREFIX_PATH=<dstmd prefix>
cmake_minimum_required(VERSION 3.22)
project(shear_driver LANGUAGES CXX)

find_package(dstmd 0.1 REQUIRED)

add_executable(shear_driver main.cpp)
target_link_libraries(shear_driver PRIVATE dstmd::dstmd)
