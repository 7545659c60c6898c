# Numbered, one-idea example programs (built with the project; not installed).
add_executable(example_01_load_and_step 01_load_and_step.cpp)
target_link_libraries(example_01_load_and_step PRIVATE teletune::control_io)
teletune_warnings(example_01_load_and_step)
