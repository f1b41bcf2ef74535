file(GLOB DSTMD_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${DSTMD_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE dstmd_lib benchmark::benchmark dstmd_build_flags)
endforeach()

# Accuracy against the time step (not a timing benchmark): tables for RESULTS.md.
add_executable(accuracy_vs_dt accuracy_vs_dt.cpp)
target_link_libraries(accuracy_vs_dt PRIVATE dstmd_lib dstmd_build_flags)
