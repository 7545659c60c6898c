// teletune::cli::run: the command set in-process, std::cout/std::cerr redirected for the call.
#include "cli_run.hpp"

#include <iostream>
#include <mutex>

#include "commands.hpp"

namespace teletune::cli {
namespace {
std::mutex g_run_mutex;

// Points a standard stream at another stream's buffer for a scope.
class Redirect {
 public:
  Redirect(std::ostream& from, std::ostream& to) : from_(from), saved_(from.rdbuf(to.rdbuf())) {}
  ~Redirect() {
    from_.flush();
    from_.rdbuf(saved_);
  }
  Redirect(const Redirect&) = delete;
  Redirect& operator=(const Redirect&) = delete;

 private:
  std::ostream& from_;
  std::streambuf* saved_;
};
}  // namespace

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  std::lock_guard<std::mutex> lock(g_run_mutex);
  install_csv_note_printer();  // the CSV reader's notes on (redirected) std::cerr, as in the executable
  Redirect o(std::cout, out), e(std::cerr, err);
  std::vector<std::string> argv;
  argv.reserve(args.size() + 1);
  argv.push_back("teletune");
  argv.insert(argv.end(), args.begin(), args.end());
  return run_cli(argv);
}

}  // namespace teletune::cli
