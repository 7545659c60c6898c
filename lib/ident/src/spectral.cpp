#include "teletune/ident/spectral.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <thread>
#include <type_traits>

#include <fftw3.h>
#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::ident {

void WelchOptions::validate() const {
  if (segment_length < 8)
    throw UsageError(fmt::format("Welch segment length {} is too short (at least 8 samples)",
                                 segment_length));
  if (!(overlap >= 0.0 && overlap < 1.0))
    throw UsageError(fmt::format("Welch overlap {} must be in [0, 1)", overlap));
}

std::size_t WelchOptions::overlap_samples() const {
  return static_cast<std::size_t>(std::floor(overlap * static_cast<double>(segment_length)));
}

std::vector<double> make_window(Window w, std::size_t n) {
  std::vector<double> v(n, 1.0);
  const double pi = std::numbers::pi;
  for (std::size_t k = 0; k < n; ++k) {
    const double c = std::cos(2.0 * pi * static_cast<double>(k) / static_cast<double>(n));
    switch (w) {
      case Window::kHann: v[k] = 0.5 - 0.5 * c; break;
      case Window::kHamming: v[k] = 0.54 - 0.46 * c; break;
      case Window::kRectangular: break;
    }
  }
  return v;
}

namespace {
struct FftwDeleter {
  void operator()(void* p) const { fftw_free(p); }
};
struct PlanDeleter {
  void operator()(fftw_plan p) const { fftw_destroy_plan(p); }
};
}  // namespace

CrossSpectrum welch_cross_spectrum(const std::vector<double>& x, const std::vector<double>& y,
                                   double sample_time, const WelchOptions& opt) {
  opt.validate();
  if (!(sample_time > 0) || !std::isfinite(sample_time))
    throw UsageError(fmt::format("sample time {} s must be positive", sample_time));
  const std::size_t L = opt.segment_length;
  if (x.size() != y.size())
    throw InputError({}, fmt::format("input and output have different lengths ({} and {})",
                                     x.size(), y.size()));
  if (x.size() < L)
    throw InputError({}, fmt::format("{} samples are fewer than one Welch segment ({} samples)",
                                     x.size(), L));
  const std::size_t step = L - opt.overlap_samples();
  const std::size_t nseg = (x.size() - L) / step + 1;
  const std::size_t nbin = L / 2 + 1;

  const std::vector<double> win = make_window(opt.window, L);
  double win_ss = 0;
  for (double w : win) win_ss += w * w;
  const double fs = 1.0 / sample_time;
  const double scale = 1.0 / (fs * win_ss);  // scaling='density'

  // Partial sums over fixed blocks of segments, added in block order: the same floating-point
  // result whatever the number of threads (and, up to 4096 segments, the plain serial sum).
  constexpr std::size_t kBlock = 4096;
  const std::size_t nblocks = (nseg + kBlock - 1) / kBlock;
  const unsigned threads = static_cast<unsigned>(std::min<std::size_t>(
      nblocks, opt.threads > 0 ? opt.threads : std::max(1u, std::thread::hardware_concurrency())));
  struct Sums {
    std::vector<double> xx, yy;
    std::vector<std::complex<double>> xy;
  };
  std::vector<Sums> block(nblocks);
  for (auto& b : block) {  // allocated here: nothing in the threads can throw
    b.xx.assign(nbin, 0.0);
    b.yy.assign(nbin, 0.0);
    b.xy.assign(nbin, {0.0, 0.0});
  }
  struct Buffers {
    std::unique_ptr<double, FftwDeleter> in;
    std::unique_ptr<fftw_complex, FftwDeleter> X, Y;
  };
  std::vector<Buffers> bufs(threads);
  for (auto& b : bufs) {
    b.in.reset(static_cast<double*>(fftw_malloc(sizeof(double) * L)));
    b.X.reset(static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * nbin)));
    b.Y.reset(static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * nbin)));
    if (!b.in || !b.X || !b.Y) throw ComputationError("out of memory for the FFT buffers");
  }
  // One plan (made here: planning is not thread-safe) for every segment, both signals and all
  // threads: new-array execution with buffers of fftw_malloc's alignment is thread-safe.
  std::unique_ptr<std::remove_pointer_t<fftw_plan>, PlanDeleter> plan(
      fftw_plan_dft_r2c_1d(static_cast<int>(L), bufs[0].in.get(), bufs[0].X.get(), FFTW_ESTIMATE));
  if (!plan) throw ComputationError("FFTW could not create a plan");

  auto work = [&](unsigned tid) {
    Buffers& bf = bufs[tid];
    auto transform = [&](const double* s, fftw_complex* dst) {
      double mean = 0;
      if (opt.detrend_mean) {
        for (std::size_t k = 0; k < L; ++k) mean += s[k];
        mean /= static_cast<double>(L);
      }
      double* b = bf.in.get();
      for (std::size_t k = 0; k < L; ++k) b[k] = (s[k] - mean) * win[k];
      fftw_execute_dft_r2c(plan.get(), b, dst);
    };
    for (std::size_t bi = tid; bi < nblocks; bi += threads) {
      Sums& acc = block[bi];
      for (std::size_t s = bi * kBlock; s < std::min(nseg, (bi + 1) * kBlock); ++s) {
        transform(x.data() + s * step, bf.X.get());
        transform(y.data() + s * step, bf.Y.get());
        const fftw_complex* xs = bf.X.get();
        const fftw_complex* ys = bf.Y.get();
        for (std::size_t k = 0; k < nbin; ++k) {
          const std::complex<double> xk(xs[k][0], xs[k][1]), yk(ys[k][0], ys[k][1]);
          acc.xx[k] += std::norm(xk);
          acc.yy[k] += std::norm(yk);
          acc.xy[k] += std::conj(xk) * yk;
        }
      }
    }
  };
  {
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);  // nothing in work() throws or allocates
    for (auto& th : pool) th.join();
  }

  CrossSpectrum out;
  out.sample_time = sample_time;
  out.segments = nseg;
  out.Sxx.assign(nbin, 0.0);
  out.Syy.assign(nbin, 0.0);
  out.Sxy.assign(nbin, {0.0, 0.0});
  for (const Sums& b : block)
    for (std::size_t k = 0; k < nbin; ++k) {
      out.Sxx[k] += b.xx[k];
      out.Syy[k] += b.yy[k];
      out.Sxy[k] += b.xy[k];
    }
  const double pi = std::numbers::pi;
  out.omega.resize(nbin);
  out.F.resize(nbin);
  out.coherence.resize(nbin);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < nbin; ++k) {
    // One-sided: double every bin except DC and (for even L) Nyquist.
    const bool edge = (k == 0) || (L % 2 == 0 && k == nbin - 1);
    const double c = scale * (edge ? 1.0 : 2.0) / static_cast<double>(nseg);
    out.Sxx[k] *= c;
    out.Syy[k] *= c;
    out.Sxy[k] *= c;
    out.omega[k] = 2.0 * pi * static_cast<double>(k) * fs / static_cast<double>(L);
    out.F[k] = out.Sxx[k] > 0 ? out.Sxy[k] / out.Sxx[k] : std::complex<double>(nan, nan);
    const double den = out.Sxx[k] * out.Syy[k];
    out.coherence[k] = den > 0 ? std::norm(out.Sxy[k]) / den : 0.0;
  }
  return out;
}

}  // namespace teletune::ident
