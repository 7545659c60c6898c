#include "teletune/core/error.hpp"

#include <semaphore.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include <fmt/format.h>

#include "teletune/core/atomic_file.hpp"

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
// The watchdog's wake-up: sem_post is async-signal-safe. Set before the handlers are installed.
sem_t g_wake;
std::atomic<bool> g_watchdog{false};
std::atomic<bool> g_reported{false};

// Only async-signal-safe work here: an atomic store and sem_post.
extern "C" void teletune_on_signal(int sig) {
  const int saved_errno = errno;
  int none = 0;
  g_signal.compare_exchange_strong(none, sig);
  if (g_watchdog.load()) ::sem_post(&g_wake);
  errno = saved_errno;
}

const char* signal_name(int sig) noexcept {
  switch (sig) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "signal";
  }
}

[[noreturn]] void watchdog(std::chrono::milliseconds grace) {
  while (::sem_wait(&g_wake) != 0) {
  }  // EINTR: wait again
  const int sig = g_signal.load();
  // The grace period lets code that polls the flag unwind and exit by itself (destructors remove
  // their temporary files); if the process is still here afterwards, end it.
  std::this_thread::sleep_for(grace);
  remove_temporary_outputs(/*keep_locked=*/true);
  report_interrupted(sig);
  ::_exit(128 + sig);
}
}  // namespace

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = teletune_on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // reads and writes of other threads resume after the handler
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

void install_interrupt_watchdog(std::chrono::milliseconds grace) {
  if (g_watchdog.load()) return;
  if (::sem_init(&g_wake, 0, 0) != 0)
    throw std::runtime_error(fmt::format("cannot create the interrupt watchdog: {}", std::strerror(errno)));
  // The watchdog thread starts with SIGINT/SIGTERM blocked, so the handler runs on another thread
  // and never interrupts the watchdog's own clean-up.
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigaddset(&block, SIGTERM);
  ::pthread_sigmask(SIG_BLOCK, &block, &old);
  std::thread(watchdog, grace).detach();
  ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
  g_watchdog.store(true);
  install_interrupt_handlers();
  // A signal that arrived before the handlers existed would have killed the process; one that
  // arrived between g_watchdog and here set the flag and woke the watchdog already.
}

int interrupt_signal() noexcept { return g_signal.load(); }

void request_interrupt(int signal) noexcept {
  g_reported.store(true);
  int none = 0;
  g_signal.compare_exchange_strong(none, signal);
}

void clear_interrupt() noexcept {
  g_signal.store(0);
  g_reported.store(false);
}

void report_interrupted(int signal) noexcept {
  if (g_reported.exchange(true)) return;
  char line[96];
  const int n = std::snprintf(line, sizeof line, "teletune: interrupted by signal %d (%s)\n", signal,
                              signal_name(signal));
  if (n > 0) {
    const ssize_t w = ::write(2, line, static_cast<std::size_t>(n) < sizeof line ? static_cast<std::size_t>(n) : sizeof line - 1);
    (void)w;
  }
}

void check_interrupted() {
  if (int s = g_signal.load(); s != 0) throw Interrupted(s);
}

}  // namespace teletune
