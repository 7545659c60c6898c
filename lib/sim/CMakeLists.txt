# Closed-loop simulation: plants, channel, wall, operator, the runtime controllers in the loop,
# scenarios (JSON and built-in reproductions of the thesis's simulations).
# lib/tuning designs the variable-impedance scenario's profiles in-process (tune's own L and H).
# orocos-kdl evaluates the generic N-DOF arm (kdl_arm.cpp); PRIVATE: no KDL type in the headers.
teletune_library(sim DEPS teletune::core teletune::control teletune::control_io teletune::network teletune::tuning
                 Eigen3::Eigen
                 PRIVATE_DEPS ${orocos_kdl_LIBRARIES}
                 PACKAGES "Eigen3 3.4 NO_MODULE" PC_REQUIRES eigen3 PC_REQUIRES_PRIVATE orocos-kdl)

# The built-in arm-7dof (thesis 5.5) runs data/scenarios/arm7_smc.json on data/arms/arm7.json:
# both are compiled into the library (regenerated when either file changes).
set(_tt_arm7 ${PROJECT_SOURCE_DIR}/data/arms/arm7.json)
set(_tt_arm7_smc ${PROJECT_SOURCE_DIR}/data/scenarios/arm7_smc.json)
file(READ ${_tt_arm7} TT_ARM7_JSON)
file(READ ${_tt_arm7_smc} TT_ARM7_SMC_JSON)
configure_file(embedded_data.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/teletune_sim_embedded.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_tt_arm7} ${_tt_arm7_smc})
target_include_directories(teletune_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
