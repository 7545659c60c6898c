# Line plots to PNG/SVG through PLplot's cairo driver.
teletune_library(plot DEPS teletune::core PRIVATE_DEPS PkgConfig::PLPLOT
                 PRIVATE_PACKAGES "PKGCONFIG PLPLOT plplot" PC_REQUIRES_PRIVATE plplot)
