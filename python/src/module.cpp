// teletune._core: the Python module's native part. Analyses go through the CLI's command set
// in-process (teletune::cli::run, apps/teletune/cli_run.hpp): results are the commands' own
// --json / CSV output, parsed here, never rebuilt. The runtime controllers are the factory's
// (tuning_file::build_controllers), bound with scalar step() calls.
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
#include "teletune/control_io/factory.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"

namespace py = pybind11;
using nlohmann::json;

namespace {

struct RunResult {
  int code;
  std::string out, err;
};

RunResult run_captured(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  int rc;
  {
    py::gil_scoped_release release;  // other Python threads (a Dask worker's) may run meanwhile
    rc = teletune::cli::run(args, out, err);
  }
  return {rc, out.str(), err.str()};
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
  std::ostringstream out, err;
  for (py::ssize_t i = 0; i < v.shape(0); ++i) {
    for (std::size_t k = 0; k < names.size(); ++k)
      args[at + 2 * k + 1] = fmt::format("{}", v(i, static_cast<py::ssize_t>(k)));  // shortest round trip
    out.str({});
    err.str({});
    int rc;
    {
      py::gil_scoped_release release;
      rc = teletune::cli::run(args, out, err);
    }
    if (rc != 0 && rc != static_cast<int>(teletune::ExitCode::kNegativeVerdict))
      return py::make_tuple(py::none(), py::make_tuple(i, rc, err.str()));
    json j;
    try {
      j = json::parse(out.str());
    } catch (const json::exception&) {
      return py::make_tuple(py::none(), py::make_tuple(i, rc, err.str().empty() ? "no JSON on stdout" : err.str()));
    }
    cols.add(j);
  }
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

// ------------------------------------------------------------------------ runtime controllers
[[noreturn]] void raise_teletune(int code, const std::string& msg) {
  py::module_::import("teletune").attr("_raise")(code, msg);
  throw std::logic_error("teletune._raise returned");  // not reached: it raises
}

using teletune::tuning_file::Controllers;
using teletune::tuning_file::MasterSmcController;
using teletune::tuning_file::SlaveSmcController;

Controllers load(const std::string& path, const std::string& profile, bool unchecked, const std::string& mode,
                 const std::string& observer, double energy_trend_tau, double contact_force,
                 double contact_release_time) {
  namespace tf = teletune::tuning_file;
  namespace ctl = teletune::control;
  tf::FactoryOptions o;
  if (profile == "L") o.slave_profile = tf::SlaveProfileChoice::kL;
  else if (profile == "H") o.slave_profile = tf::SlaveProfileChoice::kH;
  else raise_teletune(2, fmt::format("slave_profile: expected 'L' or 'H', got '{}'", profile));
  if (mode == "two_state") o.scheduler_mode = ctl::AdaptationMode::kTwoState;
  else if (mode == "continuous") o.scheduler_mode = ctl::AdaptationMode::kContinuous;
  else if (mode == "fixed") o.scheduler_mode = ctl::AdaptationMode::kFixed;
  else raise_teletune(2, fmt::format("scheduler_mode: expected two_state, continuous or fixed, got '{}'", mode));
  if (observer == "slave_received") o.scheduler_observer = ctl::AdaptationObserver::kSlaveReceived;
  else if (observer == "non_conservative") o.scheduler_observer = ctl::AdaptationObserver::kNonConservative;
  else raise_teletune(2, fmt::format("scheduler_observer: expected slave_received or non_conservative, got '{}'", observer));
  o.energy_trend_tau = energy_trend_tau;
  o.contact_force = contact_force;
  o.contact_release_time = contact_release_time;
  try {
    tf::LoadOptions lo;
    lo.check_stability = !unchecked;
    const tf::Tuning t = tf::load_tuning(path, lo);
    return tf::build_controllers(t, path, o);
  } catch (const teletune::Error& e) {
    raise_teletune(static_cast<int>(e.code()), e.what());
  } catch (const std::invalid_argument& e) {
    raise_teletune(3, e.what());
  }
}

template <class T>
T* opt_ptr(std::optional<T>& o) {
  return o ? &*o : nullptr;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "teletune's native part (use the teletune package)";

  m.def(
      "run",
      [](const std::vector<std::string>& args) {
        RunResult r = run_captured(args);
        return py::make_tuple(r.code, py::bytes(r.out), r.err);
      },
      py::arg("args"),
      "Runs `teletune args...` in-process: (exit code, stdout bytes, stderr text).");
  m.def("run_json_grid", &run_json_grid, py::arg("base"), py::arg("names"), py::arg("values"));
  m.def("csv_columns", &csv_columns, py::arg("text"), py::arg("header") = std::vector<std::string>{});

  py::enum_<teletune::control::StepStatus>(m, "StepStatus")
      .value("ok", teletune::control::StepStatus::kOk)
      .value("non_finite_input", teletune::control::StepStatus::kNonFiniteInput)
      .value("saturated", teletune::control::StepStatus::kSaturated)
      .value("model_fault", teletune::control::StepStatus::kModelFault);

  auto target = [](double ms, double bs, double ks) { return teletune::control::ImpedanceTarget{ms, bs, ks}; };
  py::class_<MasterSmcController>(m, "MasterSmc")
      .def(
          "step",
          [](MasterSmcController& c, double x, double xd, double fh, double fe_d) {
            return c.step(teletune::control::MasterSignals{x, xd, fh, fe_d});
          },
          py::arg("x"), py::arg("xd"), py::arg("fh"), py::arg("fe_d"),
          "One sample: master position x [m], speed xd [m/s], operator force fh [N], delayed environment "
          "force fe_d [N]; returns the StepStatus. The command is force().")
      .def("reset", &MasterSmcController::reset)
      .def(
          "set_target", [target](MasterSmcController& c, double ms, double bs, double ks) { return c.set_target(target(ms, bs, ks)); },
          py::arg("mbar"), py::arg("bbar"), py::arg("kbar"))
      .def("force", &MasterSmcController::force)
      .def("v", &MasterSmcController::v)
      .def("v_eq", &MasterSmcController::v_eq)
      .def("Sigma", &MasterSmcController::Sigma)
      .def_property_readonly("predictive", &MasterSmcController::predictive)
      .def("target", [](const MasterSmcController& c) {
        const auto& t = c.target();
        return py::make_tuple(t.mbar, t.bbar, t.kbar);
      }, "The desired impedance (mbar [kg], bbar [N s/m], kbar [N/m]).");
  py::class_<SlaveSmcController>(m, "SlaveSmc")
      .def(
          "step",
          [](SlaveSmcController& c, double xs, double xsd, double xm_d, double xmd_d, double fh_d, double fe,
             double fe_dd) { return c.step(teletune::control::SlaveSignals{xs, xsd, xm_d, xmd_d, fh_d, fe, fe_dd}); },
          py::arg("xs"), py::arg("xsd"), py::arg("xm_d"), py::arg("xmd_d"), py::arg("fh_d"), py::arg("fe"),
          py::arg("fe_dd"),
          "One sample of the slave's measurements and the received master signals (SI units); returns the "
          "StepStatus. The command is force().")
      .def("reset", &SlaveSmcController::reset)
      .def(
          "set_target", [target](SlaveSmcController& c, double ms, double bs, double ks) { return c.set_target(target(ms, bs, ks)); },
          py::arg("mbar"), py::arg("bbar"), py::arg("kbar"))
      .def("force", &SlaveSmcController::force)
      .def("v", &SlaveSmcController::v)
      .def("v_eq", &SlaveSmcController::v_eq)
      .def("Sigma", &SlaveSmcController::Sigma)
      .def_property_readonly("predictive", &SlaveSmcController::predictive)
      .def("target", [](const SlaveSmcController& c) {
        const auto& t = c.target();
        return py::make_tuple(t.mbar, t.bbar, t.kbar);
      }, "The desired impedance (mbar [kg], bbar [N s/m], kbar [N/m]).");
  py::class_<teletune::control::PassivityObserver>(m, "PassivityObserver")
      .def("step", &teletune::control::PassivityObserver::step, py::arg("f_h"), py::arg("v_h"), py::arg("f_e"),
           py::arg("v_e"))
      .def("energy", &teletune::control::PassivityObserver::energy)
      .def("energy_master", &teletune::control::PassivityObserver::energy_master)
      .def("energy_slave", &teletune::control::PassivityObserver::energy_slave)
      .def("trend", &teletune::control::PassivityObserver::trend);
  py::class_<teletune::control::ImpedanceScheduler>(m, "ImpedanceScheduler")
      .def(
          "step",
          [](teletune::control::ImpedanceScheduler& s, double xs, double xsd, double xm_d, double xmd_d, double fh_d,
             double fe, double fe_dd, SlaveSmcController* slave) {
            const teletune::control::SlaveSignals sig{xs, xsd, xm_d, xmd_d, fh_d, fe, fe_dd};
            return slave ? s.step(sig, *slave) : s.step(sig);
          },
          py::arg("xs"), py::arg("xsd"), py::arg("xm_d"), py::arg("xmd_d"), py::arg("fh_d"), py::arg("fe"),
          py::arg("fe_dd"), py::arg("slave") = nullptr,
          "One sample; with `slave`, retargets it (bumplessly) when the profile changes, as the runtime loop does.")
      .def("target", [](const teletune::control::ImpedanceScheduler& s) {
        const auto t = s.target();
        return py::make_tuple(t.mbar, t.bbar, t.kbar);
      })
      .def("target_changed", &teletune::control::ImpedanceScheduler::target_changed);
  py::class_<teletune::tuning_file::FrictionFeedForward>(m, "FrictionFeedForward")
      .def_readonly("joint", &teletune::tuning_file::FrictionFeedForward::joint)
      .def("torque", &teletune::tuning_file::FrictionFeedForward::torque, py::arg("q"), py::arg("qd"))
      .def("torque_simplified", &teletune::tuning_file::FrictionFeedForward::torque_simplified, py::arg("qd"));
  py::class_<Controllers>(m, "Controllers")
      .def_property_readonly(
          "master", [](Controllers& c) { return opt_ptr(c.master); }, py::return_value_policy::reference_internal)
      .def_property_readonly(
          "slave", [](Controllers& c) { return opt_ptr(c.slave); }, py::return_value_policy::reference_internal)
      .def_property_readonly(
          "scheduler", [](Controllers& c) { return opt_ptr(c.scheduler); }, py::return_value_policy::reference_internal)
      .def_property_readonly(
          "passivity", [](Controllers& c) { return &c.passivity; }, py::return_value_policy::reference_internal)
      .def_property_readonly(
          "friction", [](Controllers& c) {
            py::list l;
            py::object self = py::cast(&c, py::return_value_policy::reference);
            for (auto& f : c.friction) l.append(py::cast(&f, py::return_value_policy::reference_internal, self));
            return l;
          }, py::keep_alive<0, 1>());
  m.def("load_controllers", &load, py::arg("path"), py::arg("slave_profile") = "L", py::arg("unchecked") = false,
        py::arg("scheduler_mode") = "two_state", py::arg("scheduler_observer") = "slave_received",
        py::arg("energy_trend_tau") = 1.0, py::arg("contact_force") = 0.5, py::arg("contact_release_time") = 1.0);
}
