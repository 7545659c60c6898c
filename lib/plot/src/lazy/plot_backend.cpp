// The plotting plug-in's entry point: the addresses of plot.cpp's functions (compiled into the same
// plug-in) for the lean executable's shim. Its references to lib/core (the temporary-output registry,
// errors) bind to the executable's, so an interrupted plot is cleaned up like every other output.
#include "plot_api.hpp"

extern "C" __attribute__((visibility("default"))) int teletune_plot_fill_api_v1(teletune::plot::lazy::Api* api,
                                                                                 std::size_t size) {
  using namespace teletune::plot;
  if (!api || size != sizeof(lazy::Api)) return -1;
#define TELETUNE_PLOT_FORWARD(ret, name, id, params, args) api->id = static_cast<ret(*) params>(&name);
#include "plot_api.inc"
#undef TELETUNE_PLOT_FORWARD
  return 0;
}
