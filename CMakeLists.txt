cmake_minimum_required(VERSION 3.22)
project(dstmd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests and benchmarks only when dstmd is the project being built, not a subproject.
option(DSTMD_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(DSTMD_BUILD_BENCH "Build the Google Benchmark targets" ${PROJECT_IS_TOP_LEVEL})
# As a subproject (add_subdirectory, FetchContent) dstmd is the library alone: no CLI
# (CLI11), no install rules, unless asked for.
option(DSTMD_BUILD_CLI "Build the dstmd command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(DSTMD_INSTALL "Add dstmd's install rules (headers, library, CLI, CMake package)"
       ${PROJECT_IS_TOP_LEVEL})
option(DSTMD_NATIVE "Compile dstmd for the build machine's CPU (-march=native)" OFF)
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

include(GNUInstallDirs)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# Debian's xsimd CMake target drags in an xtl link dependency that is not needed: use the
# header-only include directory.
find_path(DSTMD_XSIMD_INCLUDE xsimd/xsimd.hpp REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(toml11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Flags of dstmd's own code (library, CLI, tests, benchmarks), never of a consumer's: the
# contact arithmetic stays IEEE (no FMA contraction) so that it matches LAMMPS and every
# ISA's per-particle passes compute bitwise the same numbers.
add_library(dstmd_build_flags INTERFACE)
target_compile_options(dstmd_build_flags INTERFACE -ffp-contract=off -Wall -Wextra)
if(DSTMD_NATIVE)
  target_compile_options(dstmd_build_flags INTERFACE -march=native)
endif()

# The library, one folder per layer (ARCHITECTURE.md): src/<layer>/*.cpp implements
# include/dstmd/<layer>/*.hpp; kernels/<group>/ holds the hot loops, one translation unit
# per instruction set, each with its own flags (the choice is made at run time in
# kernels/dispatch.cpp).
set(DSTMD_LAYERS core neighbour engine io analysis app)
set(DSTMD_LIB_SOURCES)
foreach(layer ${DSTMD_LAYERS})
  file(GLOB layer_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${layer}/*.cpp)
  list(APPEND DSTMD_LIB_SOURCES ${layer_sources})
endforeach()
file(GLOB_RECURSE DSTMD_KERNEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/*.cpp)
set(DSTMD_AVX2_FLAGS "-mavx2;-mfma")
set(DSTMD_AVX512_FLAGS "-mavx512f;-mavx512dq;-mavx512vl;-mavx512bw;-mavx2;-mfma")
# Baseline objects first: where several objects hold one inline function, the linker keeps
# the first, which must not be a wide-ISA copy (tests/kernels/check_isa_confinement.sh).
set(DSTMD_WIDE_SOURCES ${DSTMD_KERNEL_SOURCES})
list(FILTER DSTMD_KERNEL_SOURCES EXCLUDE REGEX "_avx(2|512)\\.cpp$")
list(FILTER DSTMD_WIDE_SOURCES INCLUDE REGEX "_avx(2|512)\\.cpp$")
foreach(src ${DSTMD_WIDE_SOURCES})
  if(src MATCHES "_avx512\\.cpp$")
    set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "${DSTMD_AVX512_FLAGS}")
  else()
    set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "${DSTMD_AVX2_FLAGS}")
  endif()
endforeach()

# The commit of the build (sweep manifests record it), refreshed at every build.
set(DSTMD_COMMIT_SOURCE ${PROJECT_BINARY_DIR}/generated/commit_id.cpp)
set(DSTMD_COMMIT_ARGS -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${DSTMD_COMMIT_SOURCE}
                      -DVERSION=${PROJECT_VERSION}
                      -P ${PROJECT_SOURCE_DIR}/cmake/commit_id.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${DSTMD_COMMIT_ARGS})
add_custom_target(dstmd_commit_id COMMAND ${CMAKE_COMMAND} ${DSTMD_COMMIT_ARGS}
                  BYPRODUCTS ${DSTMD_COMMIT_SOURCE} VERBATIM)

add_library(dstmd_lib STATIC ${DSTMD_KERNEL_SOURCES} ${DSTMD_LIB_SOURCES} ${DSTMD_WIDE_SOURCES}
                             ${DSTMD_COMMIT_SOURCE})
add_dependencies(dstmd_lib dstmd_commit_id)
add_library(dstmd::dstmd ALIAS dstmd_lib)
set_target_properties(dstmd_lib PROPERTIES OUTPUT_NAME dstmd EXPORT_NAME dstmd
                                           POSITION_INDEPENDENT_CODE ON)
target_compile_features(dstmd_lib PUBLIC cxx_std_17)
# include/dstmd/kernels is a link to kernels/: every header is <dstmd/...>.
target_include_directories(dstmd_lib PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(dstmd_lib SYSTEM PUBLIC $<BUILD_INTERFACE:${DSTMD_XSIMD_INCLUDE}>)
# What a consumer needs: OpenMP (simulation.hpp includes <omp.h> and its templates hold
# OpenMP loops) and the xsimd headers (aligned_vector.hpp, kernels), both PUBLIC; fmt is
# compiled code the static library calls, so it is link-only (exported as LINK_ONLY and
# found by dstmdConfig.cmake). Eigen, toml11 and nlohmann_json are header-only and used by
# .cpp files only: nothing of them is left in libdstmd.a's link interface (BUILD_INTERFACE).
target_link_libraries(dstmd_lib PUBLIC OpenMP::OpenMP_CXX
                                PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>
                                        $<BUILD_INTERFACE:toml11::toml11> fmt::fmt
                                        $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
                                        $<BUILD_INTERFACE:dstmd_build_flags>)

if(DSTMD_BUILD_CLI)
  find_package(CLI11 REQUIRED)
  add_executable(dstmd src/cli/main.cpp)
  target_link_libraries(dstmd PRIVATE dstmd_lib CLI11::CLI11 fmt::fmt toml11::toml11
                                      dstmd_build_flags)
endif()

if(DSTMD_INSTALL)
  include(cmake/install.cmake)
endif()

if(DSTMD_BUILD_TESTS)
  if(NOT DSTMD_BUILD_CLI)
    message(FATAL_ERROR "DSTMD_BUILD_TESTS needs DSTMD_BUILD_CLI (the CLI suites run dstmd)")
  endif()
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
