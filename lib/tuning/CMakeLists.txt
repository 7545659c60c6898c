# Stable-band tuning under delay (4.2.3) with NLopt, and the transparency profiles (4.3, 4.5).
teletune_library(tuning DEPS teletune::network teletune::core PRIVATE_DEPS NLopt::nlopt Boost::headers Threads::Threads)
