#pragma once
// Loads the commands plug-in (teletune-commands.so: every command, with Ceres, NLopt, FFTW, KDL,
// PLplot, matio, ...) and runs the process's command line in it. The lean executable stays free of
// those libraries, so `teletune --version` and the light commands start as fast as a small program.
#include <string>

namespace teletune::cli {

/// Exit code when a plug-in cannot be loaded (an incomplete installation), as the shell's "command
/// not found". Documented in `teletune --help`.
inline constexpr int kExitPluginMissing = 127;

/// The folder of the plug-ins: $TELETUNE_PLUGIN_DIR if set, else the executable's folder joined with
/// the build's relative path (TELETUNE_PLUGIN_RELDIR: ../lib/teletune in the build tree, the
/// install tree and the .deb alike).
std::string plugin_dir();

/// Remembers main()'s argc/argv for run_in_plugin().
void set_process_args(int argc, char** argv);

/// Runs the command line given to set_process_args() in the commands plug-in and returns its exit
/// code, or prints an error naming the plug-in's path and returns kExitPluginMissing.
int run_in_plugin();

}  // namespace teletune::cli
