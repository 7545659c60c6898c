#pragma once
// Export of a frequency response (FRD: an identified empirical response, or a model's response
// such as the transmitted impedance of `teletune transparency`) and of models, for MATLAB's
// `frd`/`tf` and python-control's `FrequencyResponseData`/`tf`. One implementation for every
// command's --frd (identify actuator, transparency).
//
// CSV (any extension but .mat): '#' comment lines first:
//   # sample_time = <T or 0>                    (0: a continuous-time response)
//   # primary: <description>                    (when the writer gives one)
//   # response <name>: <description>            (one per named extra response, in column order)
//   # model <name>: numerator = [..]; denominator = [..]; sample_time = <T or 0>; input_delay_s = <s>
// (continuous models: T = 0, coefficients in descending powers of s, the dead time as an input
// delay; the FIR: discrete, H(z) = (h0 z^(n-1) + ... + h_{n-1}) / z^(n-1), delay 0), then the
// header `omega_rad_s,real,imag,magnitude,phase_deg[,coherence][,<name>_real,<name>_imag,
// <name>_magnitude,<name>_phase_deg]...` (with a leading `joint` column for several joints) and one
// row per frequency, numbers written to round-trip exactly. The first five columns are the primary
// response in every file; `coherence` is present when the response is estimated from data (a model's
// response has none); the named extra responses share the frequency grid.
//   MATLAB:  d = readmatrix('f.csv', 'CommentStyle', '#'); G = frd(d(:,2) + 1i*d(:,3), d(:,1));
//   python:  d = numpy.loadtxt('f.csv', delimiter=',', comments='#', skiprows=1) or pandas.read_csv(comment='#')
// MAT (.mat, MATLAB 5 format via matio): variables `frequency` (N x 1, rad/s), `response`
// (N x 1 complex), `magnitude`, `phase_deg`, `Ts` (the sample time, 0: continuous), `coherence`
// when estimated from data, per named extra response `<name>` (N x 1 complex), `<name>_magnitude`,
// `<name>_phase_deg`, and per model `<name>_num`, `<name>_den`, `<name>_Ts` (0: continuous) and
// `<name>_input_delay` (s); with several joints every variable name ends in `_<joint>`.
//   MATLAB:  s = load('f.mat'); G = frd(s.response, s.frequency, s.Ts);
//            G2 = tf(s.second_order_num, s.second_order_den, 'InputDelay', s.second_order_input_delay);
//   python:  s = scipy.io.loadmat('f.mat'); control.frd(s['response'].ravel(), s['frequency'].ravel())
#include <complex>
#include <ostream>
#include <string>
#include <vector>

namespace teletune {

struct FrdModel {
  std::string name;                ///< fir, first_order, second_order
  std::vector<double> num, den;    ///< descending powers of s (continuous) or z (discrete)
  double sample_time = 0;          ///< s; 0 = continuous
  double input_delay = 0;          ///< s
};

/// A further response on the channel's frequency grid (e.g. the force fidelity Kt beside Zt).
struct FrdResponse {
  std::string name;         ///< a MATLAB identifier not ending in _<digits> (Kt, Zt_max, ...)
  std::string description;  ///< one line, written as a comment in CSV
  std::vector<std::complex<double>> response;
};

struct FrdData {
  int joint = 0;  ///< 0: a single channel (no joint column / suffix)
  double sample_time = 0;  ///< s, of the log; 0 for a continuous-time model's response
  std::vector<double> omega;  ///< rad/s
  std::vector<std::complex<double>> response;  ///< the primary response
  std::string description;  ///< of the primary response, one line (CSV "# primary: ..."); may be empty
  std::vector<double> coherence;  ///< per bin, or empty (a model's response: no column/variable)
  std::vector<FrdResponse> extra;  ///< named further responses, same length as omega
  std::vector<FrdModel> models;
};

/// Writes one or more channels as CSV (see above). Bins with a non-finite primary response are
/// skipped. All channels must have the same extra response names and all or none a coherence.
void write_frd_csv(std::ostream& os, const std::vector<FrdData>& channels);
/// Writes a MAT-file at `path` (the caller makes it atomic). Throws Error on I/O failure.
void write_frd_mat(const std::string& path, const std::vector<FrdData>& channels);
/// Writes `path` atomically (AtomicOutputFile, `inputs` for its same-file check): MAT5 when the
/// extension is .mat (any case), else CSV.
void write_frd_file(const std::string& path, const std::vector<FrdData>& channels,
                    const std::vector<std::string>& inputs = {});
/// True for a path ending in .mat (any case).
bool is_mat_path(const std::string& path);
/// Reads a file written by either writer back (the format by the extension). InputError naming
/// the file for anything else.
std::vector<FrdData> read_frd(const std::string& path);

}  // namespace teletune

// The writer was lib/ident's (identify actuator --frd) before transparency used it too.
namespace teletune::ident {
using teletune::FrdData;
using teletune::FrdModel;
using teletune::read_frd;
using teletune::write_frd_csv;
using teletune::write_frd_mat;
}  // namespace teletune::ident
