#include "command_table.hpp"

#include <algorithm>
#include <array>

namespace teletune::cli {

namespace {
constexpr std::array<PluginCommand, 9> kPluginCommands{{
    {"tune", "Maximise the stable band under delay (4.23) and build profiles L and H"},
    {"check-config", "Validate a tuning file and re-check its profiles' stability"},
    {"smc-gains", "Sliding-mode gains from the uncertainty bounds: the \"smc\" section"},
    {"identify", "Identify models from logs"},
    {"synth", "Generate seeded synthetic example logs"},
    {"simulate", "Closed-loop simulation of a teleoperation scenario or a thesis reproduction"},
    {"replay", "Run the passivity observers, the two-state logic and the force observer offline on a teleoperation log"},
    {"pipeline", "From a folder of logs to a validated tuning file: identify, tune, SMC gains, simulate, report"},
    {"zwidth", "Predicted Z-width (passive or stable virtual-wall K-B region) of a sampled haptic device"},
}};
}  // namespace

std::span<const PluginCommand> plugin_commands() { return kPluginCommands; }

std::string_view command_word(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (argv[i] && argv[i][0] != '-') return argv[i];
  return {};
}

bool is_plugin_command(std::string_view word) {
  return std::any_of(kPluginCommands.begin(), kPluginCommands.end(),
                     [&](const PluginCommand& c) { return c.name == word; });
}

}  // namespace teletune::cli
