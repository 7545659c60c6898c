# Two-port network analysis of the PF-F impedance scheme and of general hybrid matrices:
# Llewellyn absolute stability band, envelope, Raisbeck passivity, scattering, transparency.
teletune_library(network DEPS teletune::core Eigen3::Eigen BUILD_ONLY_DEPS Boost::headers
                 PACKAGES "Eigen3 3.4 NO_MODULE" PC_REQUIRES eigen3)
