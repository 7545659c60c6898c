#pragma once
// Export of an empirical frequency response (FRD) and of the identified models, for MATLAB's
// `frd`/`tf` and python-control's `FrequencyResponseData`/`tf`.
//
// CSV (any extension but .mat): '#' comment lines first, one per model:
//   # model <name>: numerator = [..]; denominator = [..]; sample_time = <T or 0>; input_delay_s = <s>
// (continuous models: T = 0, coefficients in descending powers of s, the dead time as an input
// delay; the FIR: discrete, H(z) = (h0 z^(n-1) + ... + h_{n-1}) / z^(n-1), delay 0), then the
// header `omega_rad_s,real,imag,magnitude,phase_deg,coherence` (with a leading `joint` column for
// several joints) and one row per frequency bin, numbers written to round-trip exactly.
//   MATLAB:  d = readmatrix('f.csv', 'CommentStyle', '#'); G = frd(d(:,2) + 1i*d(:,3), d(:,1));
//   python:  d = numpy.loadtxt('f.csv', delimiter=',', skiprows=...) or pandas.read_csv(comment='#')
// MAT (.mat, MATLAB 5 format via matio): variables `frequency` (N x 1, rad/s), `response`
// (N x 1 complex), `coherence`, `magnitude`, `phase_deg`, `Ts` (the log's sample time) and per
// model `<name>_num`, `<name>_den`, `<name>_Ts` (0: continuous) and `<name>_input_delay` (s);
// with several joints every variable name ends in `_<joint>`.
//   MATLAB:  s = load('f.mat'); G = frd(s.response, s.frequency, s.Ts);
//            G2 = tf(s.second_order_num, s.second_order_den, 'InputDelay', s.second_order_input_delay);
//   python:  s = scipy.io.loadmat('f.mat'); control.frd(s['response'].ravel(), s['frequency'].ravel())
#include <complex>
#include <ostream>
#include <string>
#include <vector>

namespace teletune::ident {

struct FrdModel {
  std::string name;                ///< fir, first_order, second_order
  std::vector<double> num, den;    ///< descending powers of s (continuous) or z (discrete)
  double sample_time = 0;          ///< s; 0 = continuous
  double input_delay = 0;          ///< s
};

struct FrdData {
  int joint = 0;  ///< 0: a single channel (no joint column / suffix)
  double sample_time = 0;  ///< s, of the log
  std::vector<double> omega;  ///< rad/s
  std::vector<std::complex<double>> response;
  std::vector<double> coherence;
  std::vector<FrdModel> models;
};

/// Writes one or more channels as CSV (see above). Bins with a non-finite response are skipped.
void write_frd_csv(std::ostream& os, const std::vector<FrdData>& channels);
/// Writes a MAT-file at `path` (the caller makes it atomic). Throws Error on I/O failure.
void write_frd_mat(const std::string& path, const std::vector<FrdData>& channels);
/// Reads a file written by either writer back (the format by the extension). InputError naming
/// the file for anything else.
std::vector<FrdData> read_frd(const std::string& path);

}  // namespace teletune::ident
