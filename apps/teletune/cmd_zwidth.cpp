// teletune zwidth: predicted Z-width of a sampled haptic display (lib/haptic).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>

#include <fmt/format.h>

#include "commands.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/json.hpp"
#include "teletune/haptic/zwidth.hpp"
#include "teletune/plot/plot.hpp"

namespace teletune::cli {
namespace {

using namespace haptic;

struct ZWidthCmd {
  std::optional<double> mass, damping, sample_time, cutoff, cutoff_k, b_upper;
  double quantum = 0, coulomb = 0;
  std::string tuning_path, criterion = "passivity", out_file, plot_file, cutoff_range;
  int joint = 0, compute_delay = 0, points = 41;
  bool json = false;

  int run() {
    check_plot_extension(plot_file);
    if (!mass || !damping) throw UsageError("--mass and --damping are required");
    Criterion crit;
    if (criterion == "passivity") crit = Criterion::kPassivity;
    else if (criterion == "stability") crit = Criterion::kStability;
    else throw UsageError(fmt::format("--criterion '{}': expected passivity or stability", criterion));
    HapticDevice dev;
    dev.mass = *mass;
    dev.damping = *damping;
    dev.compute_delay = compute_delay;
    dev.quantum = quantum;
    dev.coulomb_friction = coulomb;
    if (coulomb != 0 && quantum == 0)
      std::cerr << "teletune zwidth: warning: --coulomb without --quantum changes nothing (Coulomb friction only "
                   "pays for quantisation in the prediction)\n";
    std::string actuator_note = "none";
    if (!tuning_path.empty()) {
      // Analysis only (nothing runs on a robot): a file whose profile L fails the gate still loads.
      tuning_file::LoadOptions lo;
      lo.check_stability = false;
      const tuning_file::Tuning t = tuning_file::load_tuning(tuning_path, lo);
      for (const auto& n : t.notes)
        if (n.kind == tuning_file::LoadNote::Kind::kDeprecatedKey) std::cerr << "teletune zwidth: warning: " << n.message << "\n";
      if (sample_time && std::fabs(*sample_time - t.sample_time) > 1e-9 * t.sample_time)
        throw UsageError(fmt::format("--sample-time {} s differs from {}'s sample_time {} s (its dead time is in "
                                     "samples of that clock)", *sample_time, tuning_path, t.sample_time));
      sample_time = t.sample_time;
      if (t.actuator.empty())
        throw InputError(InputLocation(tuning_path), "no \"actuator\" section at /actuator (run identify actuator first)");
      const tuning_file::ActuatorJoint* a = nullptr;
      for (const auto& j : t.actuator)
        if (joint == 0 || j.joint == joint) { a = &j; break; }
      if (!a) throw UsageError(fmt::format("--joint {}: not in {}'s actuator section", joint, tuning_path));
      dev.actuator.dead_samples = a->delay_samples;
      if (a->model == "fir") {
        dev.actuator.fir_taps = a->taps;
      } else {
        dev.actuator.numerator = a->numerator;
        dev.actuator.denominator = a->denominator;
      }
      actuator_note = fmt::format("{} of joint {} from {}, dead time {} samples", a->model, a->joint, tuning_path,
                                  a->delay_samples);
    }
    if (!sample_time) throw UsageError("--sample-time is required (or --tuning FILE with its sample_time)");
    dev.sample_time = *sample_time;
    if (cutoff) {
      dev.velocity = VelocityEstimate::kDirtyDerivative;
      dev.velocity_cutoff = *cutoff;
    }
    if (std::string e = dev.validate(); !e.empty()) throw UsageError(e);
    if (points < 2 || points > 100000) throw UsageError("--points must be in [2, 100000]");
    if (b_upper && !(*b_upper > 0 && std::isfinite(*b_upper))) throw UsageError("--b-max must be > 0");
    const double T = dev.sample_time;
    double clo = 2 * std::numbers::pi, chi = std::numbers::pi / T;
    if (!cutoff_range.empty()) {
      if (std::sscanf(cutoff_range.c_str(), "%lf:%lf", &clo, &chi) != 2 || !(clo > 0) || !(chi > clo) || !std::isfinite(chi))
        throw UsageError(fmt::format("--cutoff-range '{}': expected LO:HI with 0 < LO < HI [rad/s]", cutoff_range));
    }
    if (cutoff_k && !(*cutoff_k >= 0 && std::isfinite(*cutoff_k))) throw UsageError("--cutoff-k must be >= 0");

    const ZWidth z = z_width(dev, {crit, points, b_upper.value_or(0.0)});
    const double bu = z.boundary.back().first;
    const Criterion other = crit == Criterion::kPassivity ? Criterion::kStability : Criterion::kPassivity;
    const ZWidth zo = z_width(dev, {other, points, bu});
    const double kc = cutoff_k.value_or(0.5 * z.k_max_at_b0);
    const CutoffOptimum opt = best_velocity_cutoff(dev, kc, crit, clo, chi);

    if (!out_file.empty()) {
      AtomicOutputFile f(out_file, tuning_path.empty() ? std::vector<std::string>{} : std::vector<std::string>{tuning_path});
      f.stream() << "B,K_max\n";
      for (auto [B, K] : z.boundary) f.stream() << csv_row({csv_number(B), csv_number(K)}) << "\n";
      f.commit();
    }
    if (!plot_file.empty()) {
      plot::Panel p;
      using plot::format_number;
      p.title = fmt::format("Z-width: m = {} kg, b = {} N s/m, T = {} s, {}{}", format_number(dev.mass),
                            format_number(dev.damping), format_number(T),
                            cutoff ? fmt::format("dirty derivative {} rad/s", format_number(*cutoff)) : "backward difference",
                            dev.compute_delay + dev.actuator.dead_samples
                                ? fmt::format(", delay {} samples", dev.compute_delay + dev.actuator.dead_samples)
                                : "");
      p.xlabel = "virtual damping B [N s/m]";
      p.ylabel = "largest stiffness K [N/m]";
      std::vector<double> x, y, xo, yo;
      for (auto [B, K] : z.boundary) { x.push_back(B); y.push_back(K); }
      for (auto [B, K] : zo.boundary) {  // up to where the other region ends (K_max = 0)
        xo.push_back(B);
        yo.push_back(K);
        if (!(K > 0)) break;
      }
      p.series.push_back({std::string(to_string(crit)) + " boundary", x, y});
      p.series.push_back({std::string(to_string(other)) + " boundary", xo, yo, false, true});
      p.markers.push_back({0.0, z.k_max_at_b0, fmt::format("k_max at B = 0: {} N/m", format_number(z.k_max_at_b0))});
      p.legend = plot::LegendPosition::kTopRight;
      plot::save(p, plot_file);
    }
    if (json) {
      Json j;
      j["parameters"] = {{"mass", dev.mass},
                         {"damping", dev.damping},
                         {"sample_time", T},
                         {"criterion", to_string(crit)},
                         {"velocity", to_string(dev.velocity)},
                         {"velocity_cutoff", cutoff ? Json(*cutoff) : Json(nullptr)},
                         {"compute_delay_samples", dev.compute_delay},
                         {"actuator", actuator_note},
                         {"actuator_dead_time_samples", dev.actuator.dead_samples},
                         {"tuning", tuning_path.empty() ? Json(nullptr) : Json(tuning_path)},
                         {"quantum", dev.quantum},
                         {"coulomb_friction", dev.coulomb_friction},
                         {"quantization", dev.quantum > 0
                                              ? "passivity: fc >= (quantum/2) ||h||_1 (sufficient; Abbott-Okamura "
                                                "fc > K quantum/2 for a spring without delay); stability: linear pole test"
                                              : "not modelled (exact positions)"},
                         {"points", points}};
      j["criterion"] = to_string(crit);
      j["k_max_at_b0"] = json_number(z.k_max_at_b0);
      j["b_max_at_k0"] = json_number(z.b_max_at_k0);
      j[std::string(to_string(other)) + "_k_max_at_b0"] = json_number(zo.k_max_at_b0);
      Json bd = Json::array();
      for (auto [B, K] : z.boundary) bd.push_back({B, json_number(K)});
      j["boundary"] = bd;
      j["best_velocity_cutoff"] = {{"k", opt.k},
                                   {"cutoff", opt.cutoff},
                                   {"cutoff_hz", opt.cutoff / (2 * std::numbers::pi)},
                                   {"b_max", json_number(opt.b_max)},
                                   {"b_max_backward_difference", json_number(opt.b_max_backward)},
                                   {"range", {opt.lo, opt.hi}},
                                   {"at_range_bound", opt.at_bound}};
      j["units"] = {{"mass", "kg"}, {"damping", "N s/m"}, {"sample_time", "s"}, {"k_max_at_b0", "N/m"},
                    {"b_max_at_k0", "N s/m"}, {"boundary", "[B N s/m, K_max N/m]"},
                    {"velocity_cutoff", "rad/s"}, {"cutoff", "rad/s"}, {"cutoff_hz", "Hz"},
                    {"quantum", "m per count"}, {"coulomb_friction", "N"}, {"b_max", "N s/m"},
                    {"b_max_backward_difference", "N s/m"}, {"k", "N/m"}, {"range", "rad/s"}};
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("Z-width ({}) of m = {:g} kg, b = {:g} N s/m at T = {:g} s, {}, computation delay {} samples, actuator {}\n",
                 to_string(crit), dev.mass, dev.damping, T,
                 cutoff ? fmt::format("dirty derivative {:g} rad/s", *cutoff) : "backward difference",
                 dev.compute_delay, actuator_note);
      if (dev.quantum > 0)
        fmt::print("  quantisation         {:g} m per count, Coulomb friction {:g} N (passivity: fc >= (quantum/2) "
                   "||h||_1; not in the stability test)\n", dev.quantum, dev.coulomb_friction);
      fmt::print("  k_max at B = 0       {:.8g} N/m   ({} {:.8g} N/m)\n", z.k_max_at_b0, to_string(other), zo.k_max_at_b0);
      fmt::print("  b_max at K = 0       {:.8g} N s/m\n", z.b_max_at_k0);
      fmt::print("  boundary             {} points B in [0, {:.6g}] N s/m{}\n", z.boundary.size(), bu,
                 out_file.empty() ? " (-o FILE or --json to list them)" : ", written to " + out_file);
      fmt::print("  best velocity cut-off at K = {:.6g} N/m: {:.6g} rad/s ({:.6g} Hz), b_max {:.6g} N s/m "
                 "(backward difference {:.6g}){}\n",
                 opt.k, opt.cutoff, opt.cutoff / (2 * std::numbers::pi), opt.b_max, opt.b_max_backward,
                 opt.at_bound ? "; at the end of --cutoff-range: no interior optimum" : "");
    }
    return z.k_max_at_b0 > 0 ? 0 : static_cast<int>(ExitCode::kNegativeVerdict);
  }
};

}  // namespace

void register_zwidth_commands(CLI::App& root, Registry& reg) {
  auto cmd = std::make_shared<ZWidthCmd>();
  CLI::App* a = root.add_subcommand("zwidth", "Predicted Z-width (passive or stable virtual-wall K-B region) of a sampled haptic device");
  a->footer(
      "Device m x'' + b x' = f_h - f_a, wall c_k = K x_k + B v_k under ZOH (Colgate and Brown 1994). Passivity\n"
      "is the exact sampled-data condition (Colgate-Schenkel, with the actuator filter's intra-sample ripple);\n"
      "--criterion stability uses the closed-loop poles. With the backward difference and no delay passivity\n"
      "is b > K T/2 + |B|. Encoder quantisation (--quantum DELTA in m per count, the quantisation interval\n"
      "as in Simulink's Quantizer; N counts/m is 1/N) needs the device's Coulomb friction (--coulomb fc):\n"
      "passive when also fc >= (DELTA/2) ||h||_1, h the impulse response from position to the averaged\n"
      "actuator force (Abbott-Okamura 2005: fc > K DELTA/2 for a spring, (DELTA/2)(K + 2B/T) with B >= 0).\n"
      "Quantisation does not enter --criterion stability (a linear pole test). Exit 4 when no K > 0 renders\n"
      "at B = 0.\n"
      "Example:\n  teletune zwidth --mass 0.1 --damping 1 --sample-time 0.001 --json");
  a->add_option("--mass", cmd->mass, "Device mass m [kg]");
  a->add_option("--damping", cmd->damping, "Physical damping b [N s/m]");
  a->add_option("--sample-time", cmd->sample_time, "Sample time T [s] (default: the --tuning file's)");
  a->add_option("--tuning", cmd->tuning_path, "Tuning file: its actuator section's filter and dead time, and sample_time");
  a->add_option("--joint", cmd->joint, "Actuator joint of the tuning file (default: the first)");
  a->add_option("--criterion", cmd->criterion, "passivity (default) or stability");
  a->add_option("--velocity-cutoff", cmd->cutoff,
                "Dirty-derivative velocity estimate with this cut-off [rad/s] (Tustin, as the runtime's); "
                "default backward difference");
  a->add_option("--compute-delay", cmd->compute_delay, "Computation delay [samples] (default 0)");
  a->add_option("--quantum", cmd->quantum, "Encoder quantisation interval DELTA [m per count] (default 0: exact positions)");
  a->add_option("--coulomb", cmd->coulomb, "Coulomb friction fc of the device [N] (default 0; with --quantum)");
  a->add_option("--points", cmd->points, "Boundary points (default 41)");
  a->add_option("--b-max", cmd->b_upper, "Largest B of the boundary [N s/m] (default: b_max at K = 0)");
  a->add_option("--cutoff-k", cmd->cutoff_k, "Stiffness K [N/m] for the best velocity cut-off (default k_max_at_b0 / 2)");
  a->add_option("--cutoff-range", cmd->cutoff_range, "LO:HI [rad/s] searched for the best cut-off (default 2 pi : pi/T)");
  a->add_option("-o,--out", cmd->out_file, "Write the boundary B,K_max to this CSV");
  a->add_option("--plot", cmd->plot_file, "Plot the K-B boundary (PNG, SVG or PDF)");
  a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
  reg.push_back({a, [cmd] { return cmd->run(); }});
}

}  // namespace teletune::cli
