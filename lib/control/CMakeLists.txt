# Runtime controllers: real-time code, depends on Eigen only (no JSON, NLopt, Ceres).
teletune_library(control DEPS Eigen3::Eigen PACKAGES "Eigen3 3.4 NO_MODULE" PC_REQUIRES eigen3)
