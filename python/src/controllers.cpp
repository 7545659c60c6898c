// teletune._controllers: the runtime controllers of a tuning file (tuning_file::build_controllers,
// control_io), bound with scalar step() calls; imported by the package on first use
// (teletune.load_controllers, teletune.Controllers, teletune.StepStatus), so that `import teletune`
// does not load control_io (its tuning-file writer links OpenSSL for the provenance hashes).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>

#include <fmt/format.h>

#include "teletune/control_io/factory.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"

namespace py = pybind11;

namespace {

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

// What the master and slave sliding-mode controllers share beside step(): reset, target, outputs.
template <class C>
void def_device_smc(py::class_<C>& cls) {
  cls.def("reset", &C::reset)
      .def(
          "set_target",
          [](C& c, double ms, double bs, double ks) { return c.set_target(teletune::control::ImpedanceTarget{ms, bs, ks}); },
          py::arg("mbar"), py::arg("bbar"), py::arg("kbar"))
      .def("force", &C::force)
      .def("v", &C::v)
      .def("v_eq", &C::v_eq)
      .def("Sigma", &C::Sigma)
      .def_property_readonly("predictive", &C::predictive)
      .def("target", [](const C& c) {
        const auto& t = c.target();
        return py::make_tuple(t.mbar, t.bbar, t.kbar);
      }, "The desired impedance (mbar [kg], bbar [N s/m], kbar [N/m]).");
}

}  // namespace

PYBIND11_MODULE(_controllers, m) {
  m.doc() = "teletune's runtime controllers (use the teletune package)";
  py::enum_<teletune::control::StepStatus>(m, "StepStatus")
      .value("ok", teletune::control::StepStatus::kOk)
      .value("non_finite_input", teletune::control::StepStatus::kNonFiniteInput)
      .value("saturated", teletune::control::StepStatus::kSaturated)
      .value("model_fault", teletune::control::StepStatus::kModelFault);

  py::class_<MasterSmcController> master_smc(m, "MasterSmc");
  master_smc.def(
          "step",
          [](MasterSmcController& c, double x, double xd, double fh, double fe_d) {
            return c.step(teletune::control::MasterSignals{x, xd, fh, fe_d});
          },
          py::arg("x"), py::arg("xd"), py::arg("fh"), py::arg("fe_d"),
          "One sample: master position x [m], speed xd [m/s], operator force fh [N], delayed environment "
          "force fe_d [N]; returns the StepStatus. The command is force().");
  def_device_smc(master_smc);
  py::class_<SlaveSmcController> slave_smc(m, "SlaveSmc");
  slave_smc.def(
          "step",
          [](SlaveSmcController& c, double xs, double xsd, double xm_d, double xmd_d, double fh_d, double fe,
             double fe_dd) { return c.step(teletune::control::SlaveSignals{xs, xsd, xm_d, xmd_d, fh_d, fe, fe_dd}); },
          py::arg("xs"), py::arg("xsd"), py::arg("xm_d"), py::arg("xmd_d"), py::arg("fh_d"), py::arg("fe"),
          py::arg("fe_dd"),
          "One sample of the slave's measurements and the received master signals (SI units); returns the "
          "StepStatus. The command is force().");
  def_device_smc(slave_smc);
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
      .def("torque_simplified", &teletune::tuning_file::FrictionFeedForward::torque_simplified, py::arg("qd"))
      .def("step", &teletune::tuning_file::FrictionFeedForward::step, py::arg("q"), py::arg("qd"),
           "The runtime model (with its velocity lag, if the file has one), one sample time [N m]")
      .def("reset", [](teletune::tuning_file::FrictionFeedForward& f) { f.runtime.reset(); })
      .def_property_readonly("memory_time",
                             [](const teletune::tuning_file::FrictionFeedForward& f) { return f.runtime.memory_time(); });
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
