# An outside project that builds dstmd from its source tree (add_subdirectory; FetchContent
# does the same) and links dstmd::dstmd: check_subdirectory_build.sh configures it with
# GTest, benchmark and CLI11 made unfindable, so that it fails if the subproject asks
# for them.
#   cmake -S tests/package/subdirectory_consumer -B <dir> -DDSTMD_SOURCE_DIR=<dstmd tree>
cmake_minimum_required(VERSION 3.22)
project(dstmd_subdirectory_consumer LANGUAGES CXX)

set(DSTMD_SOURCE_DIR "" CACHE PATH "The dstmd source tree")
if(NOT EXISTS "${DSTMD_SOURCE_DIR}/CMakeLists.txt")
  message(FATAL_ERROR "set DSTMD_SOURCE_DIR to the dstmd source tree")
endif()
add_subdirectory(${DSTMD_SOURCE_DIR} dstmd)

# As a subproject dstmd is the library only.
if(NOT TARGET dstmd::dstmd)
  message(FATAL_ERROR "dstmd::dstmd is not defined")
endif()
foreach(target dstmd dstmd_test_support test_packing bench_step accuracy_vs_dt)
  if(TARGET ${target})
    message(FATAL_ERROR "the subproject defines '${target}' (tests, benchmarks or CLI are on)")
  endif()
endforeach()

add_executable(shear_driver ${DSTMD_SOURCE_DIR}/examples/shear_driver/main.cpp)
target_link_libraries(shear_driver PRIVATE dstmd::dstmd)
