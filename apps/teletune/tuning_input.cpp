// Loading a tuning file given to an analysis command (simulate, replay): through the runtime
// loader's stability gate by default, or unchecked on request with a warning that says so.
#include <iostream>

#include "commands.hpp"
#include "teletune/control_io/tuning.hpp"

namespace teletune::cli {

CLI::Option* add_unchecked_option(CLI::App* a, bool& unchecked) {
  return a->add_flag("--unchecked", unchecked,
                     "Load --tuning without the runtime loader's stability gate (profile L absolutely stable from "
                     "w = 0 at d + T), to study a design the loader refuses; a warning says so. Without it such "
                     "a file is refused with exit 4, as by check-config and load_tuning");
}

tuning_file::Tuning load_tuning_input(const std::string& file, bool unchecked, const std::string& command) {
  tuning_file::Tuning t = tuning_file::load_tuning(file, {.check_stability = !unchecked});
  if (unchecked)
    for (const auto& n : t.notes)
      if (n.kind == tuning_file::LoadNote::Kind::kStability && n.message.find("unchecked") != std::string::npos)
        std::cerr << "teletune " << command << ": warning: " << n.message << "\n";
  return t;
}

}  // namespace teletune::cli
