# libFuzzer targets (fuzz_csv, fuzz_tuning, fuzz_scenario), built only with Clang (-fsanitize=fuzzer,address,
# undefined); with any other compiler this file does nothing, so tests/CMakeLists.txt can list
# "fuzz" among its subdirectories unconditionally.
# In a sanitizer tree (TELETUNE_SANITIZE, the one CI builds with clang-14) the libraries that hold
# the fuzzed readers (core: CSV; control_io: tuning files; sim: scenarios) are compiled with
# coverage instrumentation (-fsanitize=fuzzer-no-link): libFuzzer then sees the branches of the
# readers themselves, not only those of the fuzz targets' own file. The test executables that link
# these libraries get the sanitizer runtime's no-op coverage callbacks. Outside a sanitizer tree,
# for coverage-guided fuzzing of the libraries configure with
# -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined".
# Run, e.g. (libFuzzer adds new inputs to the corpus directory: use a copy):
#   cp -r <src>/tests/fuzz/corpus/csv /tmp/corpus-csv
#   bin/fuzz_csv -max_total_time=60 -max_len=4096 /tmp/corpus-csv
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  return()
endif()
if(TELETUNE_SANITIZE)
  foreach(_lib core control_io sim)
    target_compile_options(teletune_${_lib} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
endif()
foreach(_f csv tuning scenario)
  add_executable(fuzz_${_f} fuzz_${_f}.cpp)
  target_compile_features(fuzz_${_f} PRIVATE cxx_std_20)
  target_compile_options(fuzz_${_f} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(fuzz_${_f} PRIVATE -fsanitize=fuzzer,address,undefined)
  teletune_warnings(fuzz_${_f})
endforeach()
target_link_libraries(fuzz_csv PRIVATE teletune::core)
target_link_libraries(fuzz_tuning PRIVATE teletune::control_io teletune::core)
target_link_libraries(fuzz_scenario PRIVATE teletune::sim teletune::core)
