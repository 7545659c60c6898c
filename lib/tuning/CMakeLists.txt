# Stable-band tuning under delay (4.2.3) with NLopt, and the transparency profiles (4.3, 4.5).
teletune_library(tuning DEPS teletune::network teletune::core PRIVATE_DEPS NLopt::nlopt Threads::Threads
                 BUILD_ONLY_DEPS Boost::headers PRIVATE_PACKAGES "NLopt" "Threads"
                 PC_REQUIRES_PRIVATE nlopt PC_LIBS_PRIVATE -pthread)
