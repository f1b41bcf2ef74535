find_package(GTest REQUIRED)
include(GoogleTest)

# The suites mirror the layers (tests/<layer>/test_*.cpp, one executable each, its tests
# registered with ctest); tests/support/ holds what they share.
file(GLOB DSTMD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
list(FILTER DSTMD_TEST_SOURCES EXCLUDE REGEX "/support/")
add_library(dstmd_test_support STATIC support/test_support.cpp)
target_link_libraries(dstmd_test_support PUBLIC dstmd_lib GTest::gtest dstmd_build_flags)
# Suites may include the layers' private headers ("neighbour/small_sort.hpp").
target_include_directories(dstmd_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                     ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(dstmd_test_support PUBLIC
  DSTMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DSTMD_BINARY="$<TARGET_FILE:dstmd>")
foreach(src ${DSTMD_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE dstmd_test_support GTest::gtest_main)
  add_dependencies(${name} dstmd)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()

# The engine-level suites once more with 2 OpenMP threads (the default run of a 2-core
# machine). Serial, so that two 2-thread processes never share the 2 cores (OpenMP
# barriers stall badly when oversubscribed).
foreach(name test_lammps_reference test_lammps_live test_history_rebuild test_checkpoint test_neighbour_list test_near_list
             test_pair_lists
             test_conservation test_hooks test_strip_stress)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_SUFFIX ".threads2"
    PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2" RUN_SERIAL TRUE)
endforeach()

# Wider instructions stay inside the per-ISA kernels and passes in the baseline build
# (check_isa_confinement.sh says why); a -march=native build uses them everywhere.
if(NOT DSTMD_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_test(NAME IsaConfinement.OnlyPerIsaKernelsUseVexOrEvex
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kernels/check_isa_confinement.sh $<TARGET_FILE:dstmd>)
endif()

# Includes run down the layers only (tests/layers/check_include_layers.cmake); the fixture
# tree shows that the check fails on an include that runs the other way.
add_test(NAME Layers.IncludesRunDownTheLayers
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_include_layers.cmake)
add_test(NAME Layers.TheCheckRejectsIncludesAgainstTheLayers
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layers/upward_include
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_include_layers.cmake)
set_tests_properties(Layers.TheCheckRejectsIncludesAgainstTheLayers PROPERTIES
  PASS_REGULAR_EXPRESSION
  "core/widget.hpp \\(core\\) includes engine.*kernels/kernel.hpp \\(kernels\\) includes neighbour")

# The CMake package (tests/package/): an outside project builds against the installed tree
# (examples/shear_driver, and every public header), and one builds dstmd as its
# subdirectory (the library compiled once more, ~30 s on 2 cores). Each runs a build of its
# own with -j2, so it takes both processors.
if(DSTMD_INSTALL)
  add_test(NAME Package.OutsideProjectBuildsAgainstTheInstalledPackage
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/check_installed_package.sh
                   ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${CMAKE_COMMAND}
                   ${CMAKE_CXX_COMPILER} $<CONFIG>)
  set_tests_properties(Package.OutsideProjectBuildsAgainstTheInstalledPackage PROPERTIES
    PROCESSORS 2 ENVIRONMENT "OMP_NUM_THREADS=2")
endif()
add_test(NAME Package.OutsideProjectBuildsDstmdAsASubdirectory
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/check_subdirectory_build.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND} ${CMAKE_CXX_COMPILER} $<CONFIG>)
set_tests_properties(Package.OutsideProjectBuildsDstmdAsASubdirectory PROPERTIES
  PROCESSORS 2 ENVIRONMENT "OMP_NUM_THREADS=2")

# A sweep killed (SIGKILL) at 20 random moments and resumed each time, then stopped by
# SIGTERM and resumed from a corrupted newest checkpoint, ends bitwise equal to an
# uninterrupted one (~60 s on 2 cores; longer by hand: tests/cli/sweep_kill_resume.sh).
add_test(NAME Cli.SweepSurvivesKillsAtRandomMomentsAndResumesBitwise
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep_kill_resume.sh $<TARGET_FILE:dstmd>
                 ${CMAKE_CURRENT_BINARY_DIR}/sweep_kill_resume 20 8)
set_tests_properties(Cli.SweepSurvivesKillsAtRandomMomentsAndResumesBitwise PROPERTIES
  RUN_SERIAL TRUE TIMEOUT 900)

# Ensembles on existing engines (tests/cluster/README.md): members spread over
# `mpirun -np 2` ranks, and a job array on a private single-node Slurm that the test starts
# on localhost (needs root and Debian's slurm-wlm; skipped, exit 77, without them), each
# equal file by file to the members run one by one with --member.
add_test(NAME Cluster.EnsembleUnderMpirunEqualsTheMembersRunOneByOne
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/mpirun_ensemble_test.sh
                 $<TARGET_FILE:dstmd> ${CMAKE_CURRENT_BINARY_DIR}/cluster/mpirun)
add_test(NAME Cluster.EnsembleAsALocalSlurmJobArrayEqualsTheMembersRunOneByOne
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/with_local_slurm.sh
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/slurm_ensemble_test.sh
                 $<TARGET_FILE:dstmd> ${CMAKE_CURRENT_BINARY_DIR}/cluster/slurm)
set_tests_properties(Cluster.EnsembleUnderMpirunEqualsTheMembersRunOneByOne
                     Cluster.EnsembleAsALocalSlurmJobArrayEqualsTheMembersRunOneByOne PROPERTIES
  SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 600
  ENVIRONMENT "ENSEMBLE_TEST_TIMEOUT=300;WITH_LOCAL_SLURM_TIMEOUT=400")
# The kill -9 cycles through mpirun: an ensemble of two members under `mpirun -np 2`, its
# whole session killed at 20 random moments (~90 s on 2 cores).
add_test(NAME Cluster.EnsembleUnderMpirunSurvivesKillsAndResumesBitwise
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/mpirun_kill_resume.sh
                 $<TARGET_FILE:dstmd> ${CMAKE_CURRENT_BINARY_DIR}/cluster/mpirun_kill 20)
set_tests_properties(Cluster.EnsembleUnderMpirunSurvivesKillsAndResumesBitwise PROPERTIES
  SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 900)
