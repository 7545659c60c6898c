# CLI integration tests: each tests/cli/test_*.sh runs as `bash script <teletune> <source dir>`
# in a fresh temporary working directory and fails on a non-zero exit.
# Labels: every test here has "cli"; "release-only" marks a test that checks timing and the CLI's
# text only, where a sanitizer adds nothing (.ci/run's sanitizer pass runs `ctest -LE release-only`).
# COST: these whole-CLI scripts are the suite's longest tests (tens of seconds, minutes under
# ASan); a higher cost makes a parallel ctest start them first instead of leaving one for the end.
file(GLOB _scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh)
foreach(_s ${_scripts})
  get_filename_component(_n ${_s} NAME_WE)
  add_test(NAME cli_${_n}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_one.sh ${_s} $<TARGET_FILE:teletune> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_${_n} PROPERTIES TIMEOUT 900 LABELS cli COST 10)
endforeach()
# Issue 18: the seeded property test over 1e-300..1e300 (about 200 calls, each <= 2 s of CPU).
# Under the sanitizers it keeps the extreme inputs (UBSan's overflow/shift checks on them) but
# draws 8 sets per command instead of 40: the 2 s bound and the breadth are Release's job.
set_tests_properties(cli_test_property_bounded PROPERTIES LABELS "cli;property")
if(TELETUNE_SANITIZE)
  set_tests_properties(cli_test_property_bounded PROPERTIES ENVIRONMENT PROPERTY_CALLS=8)
endif()
# Signal latencies (SIGINT/SIGTERM within LIMIT_MS, no partial outputs): timing, and the same
# clean-up code paths that every other CLI test runs under the sanitizers.
set_tests_properties(cli_test_signals PROPERTIES LABELS "cli;release-only")
# The identification scripts run dozens of whole identify actuator fits (orders 1-3 at every dead
# time): ~2 min each under ASan, past the 900 s timeout. The sanitizer pass skips them
# (`-LE "release-only|sanitizer-slow"`); the identification code itself stays under the sanitizers
# through tests/ident and the other CLI scripts (issue 17: CI budget).
foreach(_t cli_test_identify_actuator cli_test_mat_logs cli_test_pipeline cli_test_real_logs
           cli_test_actuator_validation cli_test_real_log_reading)
  if(TEST ${_t})
    set_tests_properties(${_t} PROPERTIES LABELS "cli;sanitizer-slow")
  endif()
endforeach()
# Issue 17: the lean executable's table of plug-in commands against their registration.
teletune_test(cli_test_command_table SOURCES test_command_table.cpp ${PROJECT_SOURCE_DIR}/apps/teletune/command_table.cpp
              LIBS teletune::cli)
# Fast start (tests/cli/test_fast_start.sh) reads the lean executable's NEEDED entries and the
# loader's log: the same under the sanitizers. Slurm shards: cli_test_slurm_shard.
# Issue 15: teletune's friction models against the published fits of the NNFM data set (Franka
# Panda joints 2 and 7; not shipped, no license): scripts/compare-nnfm.py on the git directory of
# that repository, given by -DTELETUNE_NNFM_GITDIR=DIR or the NNFM_GITDIR environment variable at
# test time; never clones. Skipped (77) when the data set is absent. ~10 min (16 identify runs).
# --require-pinn: fails unless the best model (with poly:3) is at or below the PINN on all six logs.
set(TELETUNE_NNFM_GITDIR "" CACHE PATH "git directory of the NNFM data set (commit a343d3a) for cli_compare_nnfm")
set(_nnfm_dir)
if(TELETUNE_NNFM_GITDIR)
  set(_nnfm_dir --nnfm ${TELETUNE_NNFM_GITDIR})
endif()
add_test(NAME cli_compare_nnfm
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/compare-nnfm.py --teletune $<TARGET_FILE:teletune>
                 --no-clone --require-pinn --cache ${CMAKE_CURRENT_BINARY_DIR}/nnfm
                 --out ${CMAKE_CURRENT_BINARY_DIR}/nnfm/table.md ${_nnfm_dir})
set_tests_properties(cli_compare_nnfm PROPERTIES LABELS "cli;release-only" SKIP_RETURN_CODE 77 TIMEOUT 1800 COST 100)
