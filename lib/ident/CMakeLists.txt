# Identification from logs: spectral estimates (FFTW), FIR and continuous models, friction (Ceres).
teletune_library(ident DEPS teletune::core teletune::control Eigen3::Eigen Ceres::ceres PkgConfig::FFTW3 PRIVATE_DEPS PkgConfig::MATIO)
