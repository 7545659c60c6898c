#pragma once
// What both native parts of the Python module share (each compiles it once, with its own copy of
// teletune::cli::run and of lib/core's stop flag): the command set run in-process on a worker
// thread while the calling thread waits for it in slices and runs Python's signal handlers, and
// the vectorised loop over many command lines.
//
//   teletune._core      light (lib/core, lib/network, control_io): the light commands
//                       (stability transparency passivity sweep margin) and the controllers
//   teletune._commands  every command (teletune_cli: Ceres, NLopt, FFTW, KDL, PLplot, ...),
//                       imported by the package for a plug-in command or a --plot only
//
// Ctrl-C: a long command does not return to the interpreter, so Python's SIGINT handler (which
// only records the signal) would run when the call ends. Here the call runs on a worker thread
// with the asynchronous signals blocked (they are delivered to the waiting thread); every kSlice
// the waiting thread takes the GIL and calls PyErr_CheckSignals(). If a handler raised (the default
// SIGINT handler raises KeyboardInterrupt), the command's stop flag is set (request_interrupt, the
// flag the CLI's SIGINT handler sets): the command stops at its next check and unwinds as on
// Ctrl-C in the executable (its output file is not committed), then the flag is cleared and the
// handler's exception is raised in Python.
#include <Python.h>
#include <pybind11/pybind11.h>

#include <pthread.h>

#include <chrono>
#include <condition_variable>
#include <csignal>
#include <exception>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.hpp"
#include "teletune/core/error.hpp"

namespace teletune::python {

namespace py = pybind11;

/// The signal handlers run at least this often while a command runs.
inline constexpr std::chrono::milliseconds kSlice{50};

/// Serialises the in-process calls of both native parts: std::cout and std::cerr are process-wide,
/// and each part's teletune::cli::run only serialises its own calls. _core owns it and publishes it
/// as the capsule teletune._core._stream_mutex; _commands takes it from there (set_stream_mutex).
inline std::mutex*& stream_mutex_ptr() {
  static std::mutex* m = nullptr;
  return m;
}
inline constexpr const char* kStreamMutexCapsule = "teletune._stream_mutex";

/// Runs work() on a worker thread (SIGINT, SIGTERM and the other asynchronous signals blocked in
/// it and in the threads it starts) and waits, GIL released, running Python's signal handlers every
/// kSlice. If one raised, stops the work through the stop flag, waits for it to unwind and throws
/// py::error_already_set (the handler's exception, e.g. KeyboardInterrupt). The GIL is held on entry
/// and on return; work() must not touch Python.
template <class F>
void run_interruptible(F&& work) {
  struct State {
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    std::exception_ptr error;
  } st;
  sigset_t block, old;
  sigemptyset(&block);
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGALRM, SIGUSR1, SIGUSR2, SIGCHLD, SIGWINCH, SIGPIPE})
    sigaddset(&block, s);
  bool stopped = false;
  PyThreadState* ts = PyEval_SaveThread();
  {
    // The mask is inherited: block before starting the worker, restore here right after.
    pthread_sigmask(SIG_BLOCK, &block, &old);
    std::thread worker;
    try {
      worker = std::thread([&] {
        try {
          work();
        } catch (...) {
          st.error = std::current_exception();
        }
        std::lock_guard<std::mutex> lk(st.m);
        st.done = true;
        st.cv.notify_all();
      });
    } catch (...) {
      pthread_sigmask(SIG_SETMASK, &old, nullptr);
      PyEval_RestoreThread(ts);
      throw;
    }
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
    std::unique_lock<std::mutex> lk(st.m);
    while (!st.cv.wait_for(lk, kSlice, [&] { return st.done; })) {
      if (stopped) continue;  // stopping: wait for the work to reach its next check
      lk.unlock();
      PyEval_RestoreThread(ts);
      stopped = PyErr_CheckSignals() != 0;  // the exception stays set on this thread
      ts = PyEval_SaveThread();
      if (stopped) teletune::request_interrupt(SIGINT);
      lk.lock();
    }
    lk.unlock();
    worker.join();
  }
  PyEval_RestoreThread(ts);
  if (stopped) {
    teletune::clear_interrupt();
    throw py::error_already_set();
  }
  if (st.error) std::rethrow_exception(st.error);
}

struct RunResult {
  int code = 0;
  std::string out, err;
};

/// One command line (without the program name), interruptible as above.
inline RunResult run_captured(const std::vector<std::string>& args) {
  RunResult r;
  run_interruptible([&] {
    std::ostringstream out, err;
    std::lock_guard<std::mutex> lock(*stream_mutex_ptr());
    r.code = teletune::cli::run(args, out, err);
    r.out = out.str();
    r.err = err.str();
  });
  return r;
}

}  // namespace teletune::python
