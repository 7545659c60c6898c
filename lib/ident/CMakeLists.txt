# Identification from logs: spectral estimates (FFTW), FIR and continuous models, friction (Ceres).
teletune_library(ident DEPS teletune::core teletune::control Eigen3::Eigen Ceres::ceres PkgConfig::FFTW3
                 PRIVATE_DEPS PkgConfig::MATIO
                 PACKAGES "Eigen3 3.4 NO_MODULE" "Ceres" "PKGCONFIG FFTW3 fftw3"
                 PRIVATE_PACKAGES "PKGCONFIG MATIO matio"
                 PC_REQUIRES eigen3 fftw3 libglog PC_LIBS -lceres PC_REQUIRES_PRIVATE matio)
