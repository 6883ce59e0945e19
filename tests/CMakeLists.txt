# Every tests/test_*.c is one test program (one ctest test, run in its own process);
# every tests/test_*.sh is a shell test that gets the build's bin/ directory as $1.
file(GLOB RHEOD_C_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src ${RHEOD_C_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE rheod_core rheod_protocol rheod_datadir)
  rheod_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endforeach()
# The tests that build or inspect a sample's state directly (state.h, the model's internals:
# core/CMakeLists.txt) say so here; every other test sees the libraries' public headers only.
foreach(name test_budget test_checkpoint test_conservation test_contact test_files_hostile
        test_hard_cases test_lees_edwards test_limits test_neighbor test_oscillate test_preset
        test_recoil test_stress_control test_threads)
  target_link_libraries(${name} PRIVATE rheod_model_internal)
endforeach()
file(GLOB RHEOD_SH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh)
foreach(src ${RHEOD_SH_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${src} ${PROJECT_BINARY_DIR}/bin)
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endforeach()
# test_rheoview.sh needs chromium and node; it exits 77 when it cannot install them.
if(TEST test_rheoview)
  set_tests_properties(test_rheoview PROPERTIES SKIP_RETURN_CODE 77)
endif()
# test_slurm starts a private Slurm (as root; it installs slurm-wlm and munge when missing):
# where it cannot, it says so and exits 77, which ctest counts as skipped
if(TEST test_slurm)
  set_tests_properties(test_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
# needs a tmpfs mounted in a user namespace (unshare -rm); says so and exits 77 without one
set_tests_properties(test_daemon_full_disk PROPERTIES SKIP_RETURN_CODE 77)
# needs a python3; says so and exits 77 without one
set_tests_properties(test_python_client PROPERTIES SKIP_RETURN_CODE 77)
# test_lammps_lmp runs Debian's lmp (package lammps; installed with apt-get as root when
# missing): without it, it says so and exits 77
if(TEST test_lammps_lmp)
  set_tests_properties(test_lammps_lmp PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
