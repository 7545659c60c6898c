// The lean executable's teletune::plot (issue 17, fast start): the functions of plot.hpp forward to
// the plotting plug-in (teletune-plot.so: plot.cpp with PLplot and cairo), loaded on the first call,
// so a command that does not plot never loads PLplot, cairo, pango or fontconfig.
#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <fmt/format.h>

#include "plot_api.hpp"
#include "teletune/core/error.hpp"

#ifndef TELETUNE_PLUGIN_RELDIR
#error "TELETUNE_PLUGIN_RELDIR (the plug-ins' folder relative to the executable's) must be defined"
#endif

namespace teletune::plot {

namespace {
// Exit code of a plug-in that cannot be loaded (the CLI's kExitPluginMissing, `teletune --help`).
constexpr int kExitPluginMissing = 127;

std::string plugin_path() {
  std::filesystem::path dir;
  if (const char* d = std::getenv("TELETUNE_PLUGIN_DIR"); d && *d) {
    dir = d;
  } else {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    dir = (ec ? std::filesystem::path(".") : exe.parent_path()) / TELETUNE_PLUGIN_RELDIR;
  }
  return (dir / lazy::kPluginFile).lexically_normal().string();
}

const lazy::Api& api() {
  static lazy::Api table;
  static std::once_flag once;
  std::call_once(once, [] {
    const std::string path = plugin_path();
    // RTLD_GLOBAL is not needed: the plug-in is reached through this table only.
    void* h = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* why = ::dlerror();
      throw Error(static_cast<ExitCode>(kExitPluginMissing),
                  fmt::format("plotting needs the plug-in {}, which cannot be loaded ({}); the installation is "
                              "incomplete: reinstall teletune, or build the target teletune_plot_backend",
                              path, why ? why : "unknown reason"));
    }
    auto fill = reinterpret_cast<lazy::FillFn>(::dlsym(h, lazy::kFillSymbol));
    if (!fill || fill(&table, sizeof table) != 0)
      throw Error(static_cast<ExitCode>(kExitPluginMissing),
                  fmt::format("{} is not this teletune's plotting plug-in (no {} of this table layout)", path,
                              lazy::kFillSymbol));
  });
  return table;
}
}  // namespace

#define TELETUNE_PLOT_FORWARD(ret, name, id, params, args) \
  ret name params { return api().id args; }
#include "plot_api.inc"
#undef TELETUNE_PLOT_FORWARD

}  // namespace teletune::plot
