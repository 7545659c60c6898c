// The registry of temporary outputs (atomic_file.hpp) and the CLI's interrupt watchdog
// (error.hpp): an interrupted process leaves no temporary file or folder, exits 128 + N, and an
// output appears whole or not at all.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"

namespace fs = std::filesystem;
using namespace teletune;

namespace {

bool recorded(const std::string& path) {
  const auto v = temporary_outputs();
  return std::find(v.begin(), v.end(), path) != v.end();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class TemporaryOutputs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fmt::format("teletune-tmpout-{}-{}", ::getpid(), counter_++);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string at(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
  static inline int counter_ = 0;
};

TEST_F(TemporaryOutputs, AtomicOutputFileIsRecordedUntilCommit) {
  const std::string out = at("a.csv");
  {
    AtomicOutputFile f(out);
    EXPECT_TRUE(recorded(f.temp_path()));
    EXPECT_TRUE(fs::exists(f.temp_path()));
    f.stream() << "x\n";
    f.commit();
    EXPECT_FALSE(recorded(f.temp_path()));
  }
  EXPECT_EQ(slurp(out), "x\n");
  EXPECT_TRUE(temporary_outputs().empty());
}

TEST_F(TemporaryOutputs, AtomicOutputFileIsForgottenWhenAbandoned) {
  std::string tmp;
  {
    AtomicOutputFile f(at("b.csv"));
    tmp = f.temp_path();
    f.stream() << "partial";
  }
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_FALSE(recorded(tmp));
  EXPECT_FALSE(fs::exists(at("b.csv")));
}

TEST_F(TemporaryOutputs, FailedCreationIsForgotten) {
  const std::string bad = at("no/such/dir/c.csv");
  EXPECT_THROW(AtomicOutputFile f(bad), Error);
  EXPECT_TRUE(temporary_outputs().empty());
  EXPECT_THROW(create_temporary_output(at("d"), [] { throw std::runtime_error("no"); }), std::runtime_error);
  EXPECT_FALSE(recorded(at("d")));
}

TEST_F(TemporaryOutputs, FailedPublicationStaysRecorded) {
  const std::string p = at("e.partial");
  create_temporary_output(p, [&] { fs::create_directory(p); });
  EXPECT_THROW(publish_temporary_output(p, [] { throw std::runtime_error("rename failed"); }), std::runtime_error);
  EXPECT_TRUE(recorded(p));
  forget_temporary_output(p);
  EXPECT_FALSE(recorded(p));
  EXPECT_TRUE(fs::exists(p));  // forgetting does not remove
}

TEST_F(TemporaryOutputs, RemoveTakesFilesAndFolders) {
  const std::string folder = at("rep.partial-1");
  create_temporary_output(folder, [&] { fs::create_directories(fs::path(folder) / "steps"); });
  AtomicOutputFile inner((fs::path(folder) / "steps" / "1.json").string());
  inner.stream() << "{}";
  const std::string lone = at("lone.tmp");
  create_temporary_output(lone, [&] { std::ofstream(lone) << "y"; });
  const std::string kept = at("kept.csv");
  write_file_atomically(kept, "whole\n");
  ASSERT_EQ(temporary_outputs().size(), 3u);

  remove_temporary_outputs();
  EXPECT_FALSE(fs::exists(folder));
  EXPECT_FALSE(fs::exists(lone));
  EXPECT_TRUE(temporary_outputs().empty());
  EXPECT_EQ(slurp(kept), "whole\n");  // published outputs are not temporary
  // `inner` dies here: its file is gone already and it forgets nothing twice
}

// The watchdog, in a child process (it ends the process with _exit): a loop that never polls the
// flag still ends within the grace period plus the clean-up, with 128 + N, and leaves no temporary
// output; an output committed before the signal stays.
// The promise is 100 ms (25 ms grace plus the clean-up, measured about 30 ms on an idle machine);
// the limit leaves room for scheduling on a loaded CI machine, as tests/cli/test_signals.sh does.
constexpr double kLimitMs = 300;
struct ChildResult {
  int status = 0;
  double ms = 0;  // from the signal to the child's exit
};
ChildResult run_child(int sig, const std::string& dir, bool poll) {
  int ready[2];
  EXPECT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(ready[0]);
    install_interrupt_watchdog(std::chrono::milliseconds(25));
    write_file_atomically(dir + "/done.csv", "whole\n");
    const std::string partial = dir + "/rep.partial";
    create_temporary_output(partial, [&] { fs::create_directory(partial); });
    try {
      AtomicOutputFile f(dir + "/out.csv");
      f.stream() << "partial" << std::flush;
      char c = 'r';
      if (::write(ready[1], &c, 1) != 1) ::_exit(99);
      volatile double x = 0;
      for (;;) {  // busy, like a crossing search that does not poll
        x = x + 1;
        if (poll && interrupt_signal() != 0) check_interrupted();
      }
    } catch (const Interrupted& e) {  // the cooperative path, as in the CLI and the pipeline
      fs::remove_all(partial);
      forget_temporary_output(partial);
      report_interrupted(e.signal());
      ::_exit(128 + e.signal());
    }
  }
  ::close(ready[1]);
  char c = 0;
  EXPECT_EQ(::read(ready[0], &c, 1), 1);
  ::close(ready[0]);
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(pid, sig);
  ChildResult r;
  ::waitpid(pid, &r.status, 0);
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

TEST_F(TemporaryOutputs, WatchdogEndsANonPollingLoop) {
  for (int sig : {SIGTERM, SIGINT}) {
    const std::string d = at(fmt::format("child{}", sig));
    fs::create_directories(d);
    const ChildResult r = run_child(sig, d, /*poll=*/false);
    ASSERT_TRUE(WIFEXITED(r.status)) << "killed by the signal instead of exiting";
    EXPECT_EQ(WEXITSTATUS(r.status), 128 + sig);
    EXPECT_LT(r.ms, kLimitMs) << "signal " << sig;
    EXPECT_GE(r.ms, 24.0) << "the grace period was skipped";  // 25 ms, 1 ms of clock slack
    EXPECT_FALSE(fs::exists(d + "/out.csv"));
    EXPECT_FALSE(fs::exists(d + "/rep.partial"));
    EXPECT_EQ(slurp(d + "/done.csv"), "whole\n");
    int left = 0;
    for (const auto& e : fs::directory_iterator(d)) left += e.path().filename() != "done.csv";
    EXPECT_EQ(left, 0) << "temporary files left in " << d;
    std::printf("watchdog: signal %d ended a non-polling loop in %.1f ms\n", sig, r.ms);
  }
}

TEST_F(TemporaryOutputs, PollingLoopUnwindsAndCleansUp) {
  const std::string d = at("childpoll");
  fs::create_directories(d);
  const ChildResult r = run_child(SIGTERM, d, /*poll=*/true);
  ASSERT_TRUE(WIFEXITED(r.status));
  EXPECT_EQ(WEXITSTATUS(r.status), 128 + SIGTERM);
  EXPECT_LT(r.ms, kLimitMs);
  EXPECT_EQ(slurp(d + "/done.csv"), "whole\n");
  EXPECT_FALSE(fs::exists(d + "/rep.partial"));
  int left = 0;
  for (const auto& e : fs::directory_iterator(d)) left += e.path().filename() != "done.csv";
  EXPECT_EQ(left, 0) << "temporary files left in " << d;
  std::printf("polling loop: SIGTERM ended it in %.1f ms\n", r.ms);
}

TEST(Interrupts, LibraryUsersGetNoWatchdog) {
  // Without install_interrupt_watchdog (this test process never calls it) nothing is recorded as
  // having arrived and check_interrupted does not throw.
  EXPECT_EQ(interrupt_signal(), 0);
  EXPECT_NO_THROW(check_interrupted());
}

TEST(Interrupts, InProcessCallerSetsAndClearsTheFlag) {
  // The Python module's stop (request_interrupt from the thread that saw Ctrl-C): the work's next
  // check throws, the first signal is kept, and clear_interrupt lets the next call run.
  request_interrupt(SIGINT);
  request_interrupt(SIGTERM);
  EXPECT_EQ(interrupt_signal(), SIGINT);
  try {
    check_interrupted();
    ADD_FAILURE() << "check_interrupted did not throw";
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.signal(), SIGINT);
  }
  clear_interrupt();
  EXPECT_EQ(interrupt_signal(), 0);
  EXPECT_NO_THROW(check_interrupted());
}

}  // namespace
