#include "teletune/core/error.hpp"

#include <atomic>
#include <csignal>

#include <fmt/format.h>

namespace teletune {

std::string InputLocation::to_string() const {
  std::string s = file.empty() ? std::string("<input>") : file;
  if (line > 0) s += fmt::format(":{}", line);
  if (column > 0) s += fmt::format(":{}", column);
  if (!column_name.empty()) s += fmt::format(" (column '{}')", column_name);
  if (!json_path.empty()) s += fmt::format(" at {}", json_path);
  return s;
}

InputError::InputError(InputLocation where, const std::string& what)
    : Error(ExitCode::kBadInput, where.to_string() + ": " + what), where_(std::move(where)) {}

namespace {
std::atomic<int> g_signal{0};
extern "C" void teletune_on_signal(int sig) { g_signal.store(sig); }
}  // namespace

void install_interrupt_handlers() {
  std::signal(SIGINT, teletune_on_signal);
  std::signal(SIGTERM, teletune_on_signal);
}

int interrupt_signal() noexcept { return g_signal.load(); }

void check_interrupted() {
  if (int s = g_signal.load(); s != 0) throw Interrupted(s);
}

}  // namespace teletune
