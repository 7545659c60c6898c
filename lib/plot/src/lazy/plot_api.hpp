#pragma once
// The table of plot.hpp's functions that the plotting plug-in (teletune-plot.so, PLplot + cairo)
// fills in for the lean executable's forwarding shim (plot_lazy.cpp); one entry per line of
// plot_api.inc.
#include <cstddef>

#include "teletune/plot/plot.hpp"

namespace teletune::plot::lazy {

struct Api {
#define TELETUNE_PLOT_FORWARD(ret, name, id, params, args) ret(*id) params = nullptr;
#include "plot_api.inc"
#undef TELETUNE_PLOT_FORWARD
};

/// The plug-in's one exported symbol: fills `api` (of `size` bytes, sizeof(Api) of the caller's
/// build) and returns 0, or returns -1 for a table of another layout.
using FillFn = int (*)(Api* api, std::size_t size);
inline constexpr const char* kFillSymbol = "teletune_plot_fill_api_v1";
inline constexpr const char* kPluginFile = "teletune-plot.so";

}  // namespace teletune::plot::lazy
