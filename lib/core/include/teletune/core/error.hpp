#pragma once
// Errors and the exit codes the CLI maps them to. Library code throws these (never exits or
// prints); apps/teletune catches them once and returns the code.
#include <chrono>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace teletune {

/// Exit codes, identical for every subcommand (documented in `teletune --help` and the README).
enum class ExitCode : int {
  kSuccess = 0,
  kComputationFailure = 1,  ///< no convergence, singular problem
  kBadCommandLine = 2,      ///< unknown option, bad or out-of-range value
  kBadInput = 3,            ///< bad file content (CSV, JSON)
  kNegativeVerdict = 4,     ///< ran correctly but the verdict is negative (e.g. unstable)
};

class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

/// Bad command line or bad option value (exit 2). `option` names the offending option.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& message) : Error(ExitCode::kBadCommandLine, message) {}
};

/// Where in an input file a problem is. Empty/zero fields are omitted from the message.
struct InputLocation {
  InputLocation() = default;
  InputLocation(std::string file_, std::size_t line_ = 0, std::size_t column_ = 0,
                std::string column_name_ = {})
      : file(std::move(file_)), line(line_), column(column_), column_name(std::move(column_name_)) {}
  std::string file;
  std::size_t line = 0;     // 1-based, 0 = unknown
  std::size_t column = 0;   // 1-based field/character column, 0 = unknown
  std::string column_name;  // CSV column header, if known
  std::string json_path;    // JSON pointer such as /profiles/L/bs
  std::string to_string() const;
};

/// Bad file content (exit 3). The message starts with the location.
class InputError : public Error {
 public:
  InputError(InputLocation where, const std::string& what);
  const InputLocation& where() const noexcept { return where_; }

 private:
  InputLocation where_;
};

/// Numerical failure: no convergence, singular matrix (exit 1). Never a silent NaN.
class ComputationError : public Error {
 public:
  explicit ComputationError(const std::string& message)
      : Error(ExitCode::kComputationFailure, message) {}
};

/// Raised by long computations when SIGINT/SIGTERM arrived (exit 128 + signal).
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal) : std::runtime_error("interrupted"), signal_(signal) {}
  int signal() const noexcept { return signal_; }

 private:
  int signal_;
};

/// Install SIGINT/SIGTERM handlers that only set a flag; long loops call check_interrupted().
void install_interrupt_handlers();
/// The CLI's guarantee that SIGINT/SIGTERM end the process promptly, whether or not the running
/// code polls the flag. Installs the flag handlers above, which also wake a watchdog thread. The
/// watchdog gives the program `grace` to stop by itself (a loop calling check_interrupted() throws
/// Interrupted, and the CLI returns 128 + N after unwinding), then removes every registered
/// temporary output (remove_temporary_outputs in atomic_file.hpp), prints the message of
/// report_interrupted() and ends the process with _exit(128 + N). For a program's main() (the
/// teletune CLI), once; library users (tests, examples, lib/control) never get a watchdog.
void install_interrupt_watchdog(std::chrono::milliseconds grace = std::chrono::milliseconds(25));
/// Signal number received so far (0 if none; the first one if several arrived).
int interrupt_signal() noexcept;
/// Throws Interrupted if a signal arrived.
void check_interrupted();
/// For an in-process caller that watches for signals itself (the Python module: Ctrl-C seen by the
/// interpreter): sets the flag as the handler would, so that check_interrupted() throws from now on,
/// and marks the interruption as reported (the caller reports it; nothing is printed).
void request_interrupt(int signal) noexcept;
/// Clears the flag and the report, after the interrupted call has unwound, so the next call runs.
void clear_interrupt() noexcept;
/// Prints "teletune: interrupted by signal N (SIGxxx)" on stderr, once per process: the CLI's
/// catch of Interrupted and the watchdog both call it, whichever comes first prints.
void report_interrupted(int signal) noexcept;

}  // namespace teletune
