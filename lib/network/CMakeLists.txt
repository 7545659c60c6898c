# Two-port network analysis of the PF-F impedance scheme and of general hybrid matrices:
# Llewellyn absolute stability band, envelope, Raisbeck passivity, scattering, transparency.
teletune_library(network DEPS teletune::core Eigen3::Eigen PRIVATE_DEPS Boost::headers)
