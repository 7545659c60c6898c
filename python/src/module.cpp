// teletune._core: the Python module's native part that `import teletune` loads, kept as light as the
// lean executable (lib/core and lib/network; no Ceres, NLopt, FFTW, KDL, PLplot, OpenSSL): the light
// commands in-process (teletune::cli::run over the lean executable's command set,
// apps/teletune/commands_lean.cpp). The other commands, and plotting, are in teletune._commands
// (commands.cpp), the runtime controllers in teletune._controllers (controllers.cpp), which the
// package imports on the first call that needs them. Results are the commands' own --json / CSV
// output, parsed here, never rebuilt.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "command_table.hpp"
#include "inprocess.hpp"
#include "teletune/core/error.hpp"

namespace py = pybind11;
using nlohmann::json;

namespace {

using teletune::python::run_captured;
using teletune::python::RunResult;

// True if the command line needs teletune._commands: a command of the CLI's plug-in (command_table.cpp,
// the same table as the lean executable's), or a plot (plotting is not in this part).
bool needs_commands(const std::vector<std::string>& args) {
  std::vector<char*> argv{nullptr};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  if (teletune::cli::is_plugin_command(teletune::cli::command_word(static_cast<int>(argv.size()), argv.data())))
    return true;
  for (const auto& a : args)
    if (a == "--plot" || a.rfind("--plot=", 0) == 0) return true;
  return false;
}

// ------------------------------------------------------------------ columns of many JSON results
// One column per scalar field (nested objects flattened as "parameters.bm"; arrays skipped): a
// column of numbers (null -> inf, as json_number_or_inf reads them) is float64, of booleans bool,
// anything else (strings, booleans with nulls) an object array. A field absent at a point is null.
struct Columns {
  std::vector<std::string> order;
  std::map<std::string, std::vector<json>> cells;
  std::size_t rows = 0;

  void add(const json& j) {
    std::map<std::string, const json*> flat;
    flatten(j, "", flat);
    for (const auto& [k, v] : flat) {
      auto it = cells.find(k);
      if (it == cells.end()) {
        order.push_back(k);
        it = cells.emplace(k, std::vector<json>(rows, json(nullptr))).first;
      }
      it->second.push_back(*v);
    }
    ++rows;
    for (auto& [k, col] : cells)
      if (col.size() < rows) col.emplace_back(nullptr);
  }
  static void flatten(const json& j, const std::string& prefix, std::map<std::string, const json*>& flat) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
      if (it->is_object()) flatten(*it, key, flat);
      else if (!it->is_array()) flat[key] = &*it;
    }
  }
  py::dict to_python() const {
    py::dict d;
    for (const auto& k : order) d[py::str(k)] = column(cells.at(k));
    return d;
  }
  static py::object column(const std::vector<json>& c) {
    bool numbers = true, bools = true, any_number = false;
    for (const auto& v : c) {
      if (v.is_number()) any_number = true;
      else if (!v.is_null()) numbers = false;
      if (!v.is_boolean()) bools = false;
    }
    const auto n = static_cast<py::ssize_t>(c.size());
    if (numbers && any_number) {
      py::array_t<double> a(n);
      auto m = a.mutable_unchecked<1>();
      for (py::ssize_t i = 0; i < n; ++i)
        m(i) = c[static_cast<std::size_t>(i)].is_null() ? std::numeric_limits<double>::infinity()
                                                         : c[static_cast<std::size_t>(i)].get<double>();
      return a;
    }
    if (bools) {
      py::array_t<bool> a(n);
      auto m = a.mutable_unchecked<1>();
      for (py::ssize_t i = 0; i < n; ++i) m(i) = c[static_cast<std::size_t>(i)].get<bool>();
      return a;
    }
    py::list l;
    for (const auto& v : c) {
      if (v.is_null()) l.append(py::none());
      else if (v.is_boolean()) l.append(py::bool_(v.get<bool>()));
      else if (v.is_string()) l.append(py::str(v.get<std::string>()));
      else l.append(py::float_(v.get<double>()));
    }
    return py::module_::import("numpy").attr("array")(l, py::arg("dtype") = "object");
  }
};

// The command `base` (ending in --json) once per row of `values` (n x names.size()), each
// names[k] given values(i, k). Exit 0 and 4 (a negative verdict, still a result) are collected;
// on any other exit returns (None, (row, code, stderr)) at the first failing row.
py::tuple run_json_grid(const std::vector<std::string>& base, const std::vector<std::string>& names,
                        const py::array_t<double, py::array::c_style | py::array::forcecast>& values) {
  if (values.ndim() != 2 || static_cast<std::size_t>(values.shape(1)) != names.size())
    throw std::invalid_argument("run_json_grid: values must be n x len(names)");
  const auto v = values.unchecked<2>();
  Columns cols;
  std::vector<std::string> args = base;
  const std::size_t at = args.size();
  for (const auto& n : names) {
    args.push_back(n);
    args.emplace_back();
  }
  // The whole loop on the worker thread (one Ctrl-C check for all rows: a row's command does not
  // poll the stop flag itself, so the loop does between rows).
  std::ptrdiff_t fail_row = -1;
  int fail_rc = 0;
  std::string fail_msg;
  teletune::python::run_interruptible([&] {
    std::ostringstream out, err;
    std::lock_guard<std::mutex> lock(*teletune::python::stream_mutex_ptr());
    for (py::ssize_t i = 0; i < v.shape(0) && !teletune::interrupt_signal(); ++i) {
      for (std::size_t k = 0; k < names.size(); ++k)
        args[at + 2 * k + 1] = fmt::format("{}", v(i, static_cast<py::ssize_t>(k)));  // shortest round trip
      out.str({});
      err.str({});
      const int rc = teletune::cli::run(args, out, err);
      if (rc != 0 && rc != static_cast<int>(teletune::ExitCode::kNegativeVerdict)) {
        fail_row = i, fail_rc = rc, fail_msg = err.str();
        return;
      }
      json j;
      try {
        j = json::parse(out.str());
      } catch (const json::exception&) {
        fail_row = i, fail_rc = rc, fail_msg = err.str().empty() ? "no JSON on stdout" : err.str();
        return;
      }
      cols.add(j);
    }
  });
  if (fail_row >= 0) return py::make_tuple(py::none(), py::make_tuple(fail_row, fail_rc, fail_msg));
  return py::make_tuple(cols.to_python(), py::none());
}

// ------------------------------------------------------------------------- the sweep's CSV rows
// Columns as the CLI writes them: a column of numbers (empty cell = infinite, the CLI's CSV
// convention) is float64, of true/false bool (with empty cells, = JSON null: object with None),
// anything else an object array of str. `header` names the columns when the text has none
// (shards K > 1).
py::dict csv_columns(const std::string& text, std::vector<std::string> header) {
  std::size_t pos = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t e = text.find('\n', pos);
    if (e == std::string::npos) e = text.size();
    line = std::string_view(text).substr(pos, e - pos);
    pos = e + 1;
    return true;
  };
  auto split = [](std::string_view line) {
    std::vector<std::string_view> f;
    std::size_t s = 0;
    for (;;) {
      std::size_t c = line.find(',', s);
      f.push_back(line.substr(s, c == std::string_view::npos ? std::string_view::npos : c - s));
      if (c == std::string_view::npos) break;
      s = c + 1;
    }
    return f;
  };
  std::string_view line;
  if (header.empty()) {
    if (!next_line(line)) throw std::runtime_error("sweep: no CSV header");
    for (auto f : split(line)) header.emplace_back(f);
  }
  const std::size_t nc = header.size();
  // 0 unknown, 1 number, 2 bool, 3 string
  std::vector<int> kind(nc, 0);
  std::vector<std::vector<std::string_view>> cells(nc);
  while (next_line(line)) {
    if (line.empty()) continue;
    auto f = split(line);
    if (f.size() != nc) throw std::runtime_error(fmt::format("sweep: a CSV row has {} cells, the header {}", f.size(), nc));
    for (std::size_t k = 0; k < nc; ++k) {
      cells[k].push_back(f[k]);
      if (f[k].empty() || kind[k] == 3) continue;
      int kk;
      if (f[k] == "true" || f[k] == "false") kk = 2;
      else {
        double d;
        auto r = std::from_chars(f[k].data(), f[k].data() + f[k].size(), d);
        kk = (r.ec == std::errc() && r.ptr == f[k].data() + f[k].size()) ? 1 : 3;
      }
      kind[k] = kind[k] == 0 ? kk : (kind[k] == kk ? kk : 3);
    }
  }
  py::dict d;
  py::object np_array = py::module_::import("numpy").attr("array");
  for (std::size_t k = 0; k < nc; ++k) {
    const auto& c = cells[k];
    const auto n = static_cast<py::ssize_t>(c.size());
    bool empties = false;
    for (auto s : c) empties |= s.empty();
    if (kind[k] == 1 || (kind[k] == 0 && n > 0)) {
      py::array_t<double> a(n);
      auto m = a.mutable_unchecked<1>();
      for (py::ssize_t i = 0; i < n; ++i) {
        auto s = c[static_cast<std::size_t>(i)];
        double x = std::numeric_limits<double>::infinity();
        if (!s.empty()) std::from_chars(s.data(), s.data() + s.size(), x);
        m(i) = x;
      }
      d[py::str(header[k])] = a;
    } else if (kind[k] == 2 && !empties) {
      py::array_t<bool> a(n);
      auto m = a.mutable_unchecked<1>();
      for (py::ssize_t i = 0; i < n; ++i) m(i) = c[static_cast<std::size_t>(i)] == "true";
      d[py::str(header[k])] = a;
    } else {
      py::list l;
      for (auto s : c) {
        if (s.empty()) l.append(py::none());
        else if (kind[k] == 2) l.append(py::bool_(s == "true"));
        else l.append(py::str(std::string(s)));
      }
      d[py::str(header[k])] = np_array(l, py::arg("dtype") = "object");
    }
  }
  return d;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "teletune's native part, light (use the teletune package)";
  static std::mutex stream_mutex;
  teletune::python::stream_mutex_ptr() = &stream_mutex;
  m.attr("_stream_mutex") = py::capsule(&stream_mutex, teletune::python::kStreamMutexCapsule);
  m.def("needs_commands", &needs_commands, py::arg("args"),
        "True if `teletune args...` needs teletune._commands (a command of the plug-in, or --plot).");

  m.def(
      "run",
      [](const std::vector<std::string>& args) {
        RunResult r = run_captured(args);
        return py::make_tuple(r.code, py::bytes(r.out), r.err);
      },
      py::arg("args"),
      "Runs `teletune args...` (a light command) in-process: (exit code, stdout bytes, stderr text).");
  m.def("run_json_grid", &run_json_grid, py::arg("base"), py::arg("names"), py::arg("values"));
  m.def("csv_columns", &csv_columns, py::arg("text"), py::arg("header") = std::vector<std::string>{});
}
