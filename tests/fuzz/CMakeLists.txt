# libFuzzer targets for the input readers (README.md in this directory). Configured only
# with -DDSTMD_FUZZ=ON and clang; the whole library is then built with the sanitizers.
foreach(name fuzz_lammps_data fuzz_lammps_dump fuzz_profile fuzz_checkpoint)
  add_executable(${name} ${name}.cpp)
  # dstmd_build_flags: the harnesses are dstmd code like the tests (warnings, no FMA).
  target_link_libraries(${name} PRIVATE dstmd_lib dstmd_build_flags)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
