#pragma once
// The FRD export moved to lib/core (teletune/core/frd.hpp) so that lib/network's transparency
// uses the same writer; the teletune::ident names stay as aliases.
#include "teletune/core/frd.hpp"
