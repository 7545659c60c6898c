# Closed-loop simulation: plants, channel, wall, operator, the runtime controllers in the loop,
# scenarios (JSON and built-in reproductions of the thesis's simulations).
teletune_library(sim DEPS teletune::core teletune::control teletune::control_io Eigen3::Eigen)
