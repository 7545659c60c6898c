#pragma once
// Seeded synthetic actuator logs (thesis 6.3.1): the feed-forward torque u = tau_fw is a
// broadband excitation, the applied torque is
//   tau[k] = F_zoh(q) tau_fw[k - d] + e[k],
// with F the thesis's F1 = 74.93/(s + 72.9) (6.12) or F2 = (-24.42 s + 2.486e4)/(s^2 + 304.3 s +
// 2.486e4) (6.11), ZOH-discretised at T (default 4 ms), d the read delay (default one sample)
// and e white Gaussian noise scaled so that 10 log10(var(clean tau) / var(e)) = SNR dB.
// Excitation: white Gaussian with standard deviation `amplitude` (flat spectrum to Nyquist).
// Random numbers: SplitMix64 seeded with (seed, joint) and Box-Muller, so the logs are the same
// on every platform and standard library.
#include <cstdint>
#include <string>
#include <vector>

#include "teletune/ident/tf_fit.hpp"

namespace teletune::ident {

enum class ThesisFilter { kF1, kF2 };

/// The thesis's identified filters.
ContinuousTf thesis_filter(ThesisFilter f);

struct SynthActuatorOptions {
  ThesisFilter filter = ThesisFilter::kF2;
  double sample_time = 0.004;  ///< s
  double duration = 60.0;      ///< s
  int delay = 1;               ///< read delay in samples
  double snr_db = 30.0;        ///< output signal-to-noise ratio; inf = no noise
  double amplitude = 1.0;      ///< N m, standard deviation of the excitation
  std::uint64_t seed = 1;
  std::vector<int> joints = {1};  ///< one channel pair per joint (independent streams)
  void validate() const;          ///< UsageError naming the field
  std::size_t samples() const;    ///< floor(duration / sample_time) + 1
};

struct SynthActuatorLog {
  std::vector<double> time;                 ///< s, k T
  std::vector<std::vector<double>> input;   ///< per joint: tau_fw
  std::vector<std::vector<double>> output;  ///< per joint: tau (noisy)
};

SynthActuatorLog synth_actuator(const SynthActuatorOptions& options);

}  // namespace teletune::ident
