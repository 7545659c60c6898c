# Sampled haptic display analysis: Z-width (passive / stable virtual-wall K-B region) of a device
# under ZOH with velocity estimate, delays and actuator filter; brute-force simulations that check it
# (lib/control privately: the simulation runs the runtime DirtyDerivative).
teletune_library(haptic DEPS teletune::core Eigen3::Eigen PRIVATE_DEPS teletune::control)
