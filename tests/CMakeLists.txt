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
