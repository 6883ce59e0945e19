# Every tests/test_*.c is one test program (one ctest test, run in its own process), written
# with tests/testutil.h: `build/bin/test_x --list` names its cases, `build/bin/test_x case ...`
# runs only those; every tests/test_*.sh is a shell test that gets the build's bin/ directory
# as $1.
#
# Each test's timeout is 10 times its measured time, at least 60 s.  The times are seconds in
# the Release build on the 2-core development machine.  For a C test it is the longest of three
# runs (two one test at a time, one under ctest -j2) while other builds and a campaign shared
# the machine (measured for issue 19: the same test took up to 5 times longer in the busiest
# run); for a shell test one run (ctest -j1) beside a campaign: most of a shell test's time is
# waiting on the daemon, which varies less with the load.  A sanitizer build (RHEOD_SANITIZE)
# runs 3-10 times slower, so its timeouts are 5 times longer again.  (5 times and 30 s were
# tried first: on a machine loaded by a campaign and four builds the Release test_rheometer_osc
# took 102 s against its 32, within a factor 5 but with no margin for a busier CI machine.)  A new test without a time here
# gets 600 s until it is measured.
set(RHEOD_TEST_SECONDS
    test_budget 11          test_checkpoint 84      test_conservation 6     test_contact 2
    test_corr 20            test_datadir 1          test_files_hostile 35   test_h5md 54
    test_hard_cases 9       test_hist 34            test_lammps_data 26     test_lees_edwards 2
    test_limits 56          test_measure 14         test_neighbor 17        test_osc_phase 1
    test_oscillate 36       test_preset 2           test_protocol 2         test_recoil 38
    test_stats 17           test_stress_control 44  test_switch 2           test_threads 68
    test_campaign 173               test_daemon_analysis 3          test_daemon_badinput 8
    test_daemon_bounds 9            test_daemon_clients 12          test_daemon_config 3
    test_daemon_doc 4               test_daemon_files 11            test_daemon_full_disk 2
    test_daemon_hostile_files 13    test_daemon_lifecycle 7         test_daemon_messages 2
    test_daemon_preset 3            test_daemon_session 5           test_daemon_signals 20
    test_daemon_slow 20             test_daemon_stalled 216         test_daemon_stream 3
    test_daemon_stress 11           test_daemon_tcp 3               test_docs_in_step 3
    test_python_client 7            test_rheoctl 8                  test_rheoctl_fake 6
    test_rheometer_osc 32           test_rheometer_tests 19         test_seed_check 1
    test_series_tool 3)
set(rheod_test_scale 10)
if(RHEOD_SANITIZE)
  set(rheod_test_scale 50)
endif()
# Sets the TIMEOUT of the test name from RHEOD_TEST_SECONDS (600 s when it has no time there).
function(rheod_test_timeout name)
  list(FIND RHEOD_TEST_SECONDS ${name} at)
  set(timeout 600)
  if(at GREATER_EQUAL 0)
    math(EXPR at "${at} + 1")
    list(GET RHEOD_TEST_SECONDS ${at} secs)
    math(EXPR timeout "${secs} * ${rheod_test_scale}")
    if(timeout LESS 60)
      set(timeout 60)
    endif()
  endif()
  # the measured time is also the COST ctest orders by: the long tests start first, so under
  # -j2 they run beside the short ones instead of alone at the end (a fresh clone has no
  # CTestCostData yet; without this test_slurm, the last by name, ran alone for 6 min)
  if(at GREATER_EQUAL 0)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} COST ${secs})
  else()
    set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout})
  endif()
endfunction()
file(GLOB RHEOD_C_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src ${RHEOD_C_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE rheod_core rheod_protocol rheod_datadir)
  rheod_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  rheod_test_timeout(${name})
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
  rheod_test_timeout(${name})
endforeach()
# test_rheoview.sh needs chromium and node; it exits 77 when it cannot install them.
if(TEST test_rheoview)
  set_tests_properties(test_rheoview PROPERTIES SKIP_RETURN_CODE 77)
endif()
# test_slurm starts a private Slurm (as root; it installs slurm-wlm and munge when missing):
# where it cannot, it says so and exits 77, which ctest counts as skipped
if(TEST test_slurm)
  set_tests_properties(test_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 COST 300)
endif()
# needs a tmpfs mounted in a user namespace (unshare -rm); says so and exits 77 without one
set_tests_properties(test_daemon_full_disk PROPERTIES SKIP_RETURN_CODE 77)
# read recordings with Debian's python3-h5py / python3-mdanalysis (installed with apt-get when
# missing, as root); where they cannot be had the tests say so and exit 77
set_tests_properties(test_h5md_h5py test_h5md_mdanalysis PROPERTIES SKIP_RETURN_CODE 77)
# needs a python3; says so and exits 77 without one
set_tests_properties(test_python_client PROPERTIES SKIP_RETURN_CODE 77)
# test_lammps_lmp runs Debian's lmp (package lammps; installed with apt-get as root when
# missing): without it, it says so and exits 77
if(TEST test_lammps_lmp)
  set_tests_properties(test_lammps_lmp PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
