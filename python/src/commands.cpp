// teletune._commands: every command of the CLI in-process (teletune_cli, the code of the CLI's
// commands plug-in teletune-commands.so: Ceres, NLopt, FFTW, KDL, PLplot, ...), imported by the
// package only for a command that teletune._core does not have (_core.needs_commands). The
// calls go through the same interruptible runner as _core's (inprocess.hpp), serialised with
// them on _core's stream mutex.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "inprocess.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_commands, m) {
  m.doc() = "teletune's native part, every command (use the teletune package)";
  py::capsule c = py::module_::import("teletune._core").attr("_stream_mutex");
  teletune::python::stream_mutex_ptr() = c.get_pointer<std::mutex>();
  m.def(
      "run",
      [](const std::vector<std::string>& args) {
        teletune::python::RunResult r = teletune::python::run_captured(args);
        return py::make_tuple(r.code, py::bytes(r.out), r.err);
      },
      py::arg("args"), "Runs `teletune args...` in-process: (exit code, stdout bytes, stderr text).");
}
