#include "plugin_loader.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string_view>

#include <fmt/format.h>

#include "command_table.hpp"

#ifndef TELETUNE_PLUGIN_RELDIR
#error "TELETUNE_PLUGIN_RELDIR (the plug-ins' folder relative to the executable's) must be defined"
#endif

namespace teletune::cli {

namespace {
int g_argc = 0;
char** g_argv = nullptr;
// The plug-in's one exported symbol (plugin_entry.cpp, plugin.map).
using EntryFn = int (*)(int, char**);
constexpr const char* kEntry = "teletune_commands_main";
constexpr const char* kPluginFile = "teletune-commands.so";
}  // namespace

std::string plugin_dir() {
  if (const char* d = std::getenv("TELETUNE_PLUGIN_DIR"); d && *d) return d;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path dir = ec ? std::filesystem::path(".") : exe.parent_path();
  return (dir / TELETUNE_PLUGIN_RELDIR).lexically_normal().string();
}

void set_process_args(int argc, char** argv) {
  g_argc = argc;
  g_argv = argv;
}

int run_in_plugin() {
  const std::string path = (std::filesystem::path(plugin_dir()) / kPluginFile).string();
  const std::string_view word = command_word(g_argc, g_argv);
  const std::string who = word.empty() ? "teletune" : fmt::format("teletune {}", word);
  // RTLD_LOCAL: the plug-in's symbols stay its own (plugin.map exports only the entry point).
  void* h = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    const char* why = ::dlerror();
    std::cerr << fmt::format("{}: error: this command is in the plug-in {}, which cannot be loaded ({}); the "
                             "installation is incomplete: reinstall teletune, or build the target "
                             "teletune_commands (set TELETUNE_PLUGIN_DIR to use another folder)\n",
                             who, path, why ? why : "unknown reason");
    return kExitPluginMissing;
  }
  auto entry = reinterpret_cast<EntryFn>(::dlsym(h, kEntry));
  if (!entry) {
    std::cerr << fmt::format("{}: error: {} has no entry point {} (a plug-in of another teletune version?)\n", who,
                             path, kEntry);
    return kExitPluginMissing;
  }
  // Not closed: the plug-in's objects (and its interrupt watchdog) live until the process ends.
  return entry(g_argc, g_argv);
}

}  // namespace teletune::cli
