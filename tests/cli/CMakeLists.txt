# CLI integration tests: each tests/cli/test_*.sh runs as `bash script <teletune> <source dir>`
# in a fresh temporary working directory and fails on a non-zero exit.
file(GLOB _scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh)
foreach(_s ${_scripts})
  get_filename_component(_n ${_s} NAME_WE)
  add_test(NAME cli_${_n}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_one.sh ${_s} $<TARGET_FILE:teletune> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_${_n} PROPERTIES TIMEOUT 900)
endforeach()
# Issue 18: the seeded property test over 1e-300..1e300 (about 200 calls, each <= 2 s of CPU).
set_tests_properties(cli_test_property_bounded PROPERTIES LABELS property)
