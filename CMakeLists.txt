cmake_minimum_required(VERSION 3.22)
project(dstmd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DSTMD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DSTMD_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(DSTMD_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)
option(DSTMD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; sanitizers everywhere)" OFF)
if(DSTMD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DSTMD_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Every object is instrumented for coverage and checked by ASan and UBSan; UBSan stops at
  # its first report so that the fuzzer keeps the input.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
# Debian's xsimd CMake target drags in an xtl link dependency that is not needed: use the
# header-only include directory.
find_path(DSTMD_XSIMD_INCLUDE xsimd/xsimd.hpp REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)

# The library: everything in src/ except the command-line entry point.
file(GLOB DSTMD_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER DSTMD_LIB_SOURCES EXCLUDE REGEX ".*/src/main\\.cpp$")
# Kernels: one translation unit per instruction set, each with its own flags; the choice
# is made at run time (kernels/contact_kernel_dispatch.cpp).
set(DSTMD_KERNEL_SOURCES
  kernels/contact_kernel_dispatch.cpp
  kernels/contact_observables.cpp
  kernels/contact_kernel_reference.cpp
  kernels/contact_kernel_sse2.cpp
  kernels/contact_kernel_avx2.cpp
  kernels/contact_kernel_avx512.cpp
  kernels/particle_pass_baseline.cpp
  kernels/particle_pass_avx2.cpp
  kernels/particle_pass_avx512.cpp)
set_source_files_properties(kernels/contact_kernel_avx2.cpp kernels/particle_pass_avx2.cpp
  PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
set_source_files_properties(kernels/contact_kernel_avx512.cpp kernels/particle_pass_avx512.cpp
  PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;-mavx512bw;-mavx2;-mfma")
add_library(dstmd_lib STATIC ${DSTMD_LIB_SOURCES} ${DSTMD_KERNEL_SOURCES})
set_target_properties(dstmd_lib PROPERTIES OUTPUT_NAME dstmd POSITION_INDEPENDENT_CODE ON)
target_include_directories(dstmd_lib PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
target_include_directories(dstmd_lib SYSTEM PUBLIC ${DSTMD_XSIMD_INCLUDE})
target_link_libraries(dstmd_lib PUBLIC OpenMP::OpenMP_CXX Eigen3::Eigen toml11::toml11
  fmt::fmt)
target_compile_options(dstmd_lib PRIVATE -Wall -Wextra)
# Contact arithmetic must stay IEEE (no -ffast-math, no FMA contraction) to match LAMMPS.
target_compile_options(dstmd_lib PUBLIC -ffp-contract=off)
if(DSTMD_NATIVE)
  target_compile_options(dstmd_lib PUBLIC -march=native)
endif()

add_executable(dstmd src/main.cpp)
target_link_libraries(dstmd PRIVATE dstmd_lib CLI11::CLI11)
target_compile_options(dstmd PRIVATE -Wall -Wextra)

if(DSTMD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DSTMD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(DSTMD_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
