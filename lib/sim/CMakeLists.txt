# Closed-loop simulation: plants, channel, wall, operator, the runtime controllers in the loop,
# scenarios (JSON and built-in reproductions of the thesis's simulations).
# lib/tuning designs the variable-impedance scenario's profiles in-process (tune's own L and H).
# orocos-kdl evaluates the generic N-DOF arm (kdl_arm.cpp); PRIVATE: no KDL type in the headers.
teletune_library(sim DEPS teletune::core teletune::control teletune::control_io teletune::network teletune::tuning
                 Eigen3::Eigen
                 PRIVATE_DEPS ${orocos_kdl_LIBRARIES}
                 PACKAGES "Eigen3 3.4 NO_MODULE" PC_REQUIRES eigen3 PC_REQUIRES_PRIVATE orocos-kdl)
