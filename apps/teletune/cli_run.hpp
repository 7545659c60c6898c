#pragma once
// The CLI's command set called in-process (the Python module's one way into teletune): the same
// parsing, checks, JSON and exit codes as the executable, without what belongs to a process of
// its own (no signal handlers are installed, nothing calls exit).
#include <iosfwd>
#include <string>
#include <vector>

namespace teletune::cli {

/// Runs `teletune args...` (args without the program name, e.g. {"stability", "--bm", "4", ...})
/// and returns its exit code (0 ok, 1 numerical failure, 2 bad command line, 3 bad file content,
/// 4 negative verdict). What the command writes to std::cout goes to `out`, std::cerr (errors,
/// warnings, notes) to `err`; text written with C stdio (the human-readable reports of some
/// commands) is not captured, so callers wanting data pass --json or -o. One call at a time in a
/// process (the standard streams are process-wide): concurrent calls wait for each other.
/// Interrupts: no handler or watchdog is installed; a caller that sees a signal itself stops the
/// call with teletune::request_interrupt() from another thread (the command stops at its next
/// check of the flag, as on SIGINT in the executable: exit 128 + N, no output file committed) and
/// calls teletune::clear_interrupt() once it has returned (python/src/inprocess.hpp).
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace teletune::cli
