// The out-of-line functions of teletune/plot/plot.hpp, one line each:
//   TELETUNE_PLOT_FORWARD(return type, name, unique id, (parameters without defaults), (arguments))
// plot_lazy.cpp expands each line into the forwarding definition in the lean executable and
// plot_backend.cpp into the plug-in's table entry. A new out-of-line function (a `save` overload)
// in plot.hpp needs exactly one line here; inline functions of the header need none.
TELETUNE_PLOT_FORWARD(void, save, save_figure, (const Figure& figure, const std::string& path), (figure, path))
TELETUNE_PLOT_FORWARD(void, save, save_panels,
                      (const std::vector<Panel>& panels, const std::string& path, int width_px, int height_px_per_panel),
                      (panels, path, width_px, height_px_per_panel))
TELETUNE_PLOT_FORWARD(void, save, save_heat_map, (const HeatMap& h, const std::string& path, int width_px, int height_px),
                      (h, path, width_px, height_px))
