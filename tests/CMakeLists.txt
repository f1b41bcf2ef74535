find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is one test executable; its tests are registered with ctest.
file(GLOB DSTMD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${DSTMD_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)
  target_link_libraries(${name} PRIVATE dstmd_lib GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    DSTMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DSTMD_BINARY="$<TARGET_FILE:dstmd>")
  add_dependencies(${name} dstmd)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()

# The engine-level suites once more with 2 OpenMP threads (the default run of a 2-core
# machine). Serial, so that two 2-thread processes never share the 2 cores (OpenMP
# barriers stall badly when oversubscribed).
foreach(name test_lammps_reference test_lammps_live test_history_rebuild test_checkpoint test_neighbour_list test_near_list
             test_conservation test_hooks test_strip_stress)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_SUFFIX ".threads2"
    PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2" RUN_SERIAL TRUE)
endforeach()

# Wider instructions stay inside the per-ISA kernels and passes in the baseline build
# (check_isa_confinement.sh says why); a -march=native build uses them everywhere.
if(NOT DSTMD_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_test(NAME IsaConfinement.OnlyPerIsaKernelsUseVexOrEvex
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_isa_confinement.sh $<TARGET_FILE:dstmd>)
endif()
