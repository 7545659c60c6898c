// Options every command that reads a log shares (--nan), and the reader's notes on stderr.
#include <iostream>

#include <fmt/format.h>

#include "commands.hpp"
#include "teletune/core/csv.hpp"

namespace teletune::cli {

CLI::Option* add_nan_option(CLI::App* a, NonFinitePolicy& policy) {
  return a
      ->add_option_function<std::string>(
          "--nan",
          [&policy](const std::string& s) {
            if (!nonfinite_policy_from_string(s, policy) || policy == NonFinitePolicy::kAllow)
              throw CLI::ValidationError("--nan", fmt::format("expected error, drop or interpolate, got '{}'", s));
          },
          "Missing (empty) or non-finite cells in the columns read: error (default: refused with the line "
          "and column), drop (rows removed), interpolate (linear in the time column, rows at the ends "
          "dropped); counts are reported on stderr")
      ->type_name("error|drop|interpolate");
}

void install_csv_note_printer() {
  set_csv_note_hook([](const std::string& file, const std::string& note) {
    std::cerr << fmt::format("teletune: note: {}: {}\n", file, note);
  });
}

}  // namespace teletune::cli
