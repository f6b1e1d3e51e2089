// Kernel design (paper Sect. 6.1-6.4): the inverse transfer function on the window's FFT bins and
// the FIR kernels g^(c) that reproduce "keep position c of the calibrated window"
// (docs/calibration.md, "FIR equivalence"), or least-squares kernels fitted to 1/alpha
// (KernelDesign::kLeastSquares, LeastSquaresKernel.hpp; docs/calibration.md 9); and the weight of
// the window-weighted spin fit.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "calibration/CalibrationParams.hpp"
#include "calibration/TransferFunction.hpp"

namespace staff::calibration {

// alpha(f) as the calibration uses it: the table read with params.interpolation, |alpha| raised to
// params.minGainVPerNt when that is set (phase kept).
std::complex<double> effectiveAlpha(const TransferFunction& tf, const CalibrationParams& params,
                                    double f);

struct ComponentKernel {
  // H_n = 1/alpha(f_n) for f_cut <= f_n <= f_max, else 0; n = 0..N/2, f_n = n fs / N; the Nyquist
  // bin is made real (its real part), as Re(IFFT) would. The reference calibrator's route for
  // windowed-inverse kernels; the target of every design.
  std::vector<std::complex<double>> inverseResponse;
  // Windowed inverse only: h = IFFT(H) (real, length N): h[m] = (1/N) sum_n H_n e^{2 pi i n m / N}.
  std::vector<double> impulse;
  // One kernel per kept position c = firstKept() + i, i < Nshift, length N: windowed inverse
  // g^(c)_j = h[(c - j) mod N] w_j; least squares the fitted taps. Output at window start s:
  // y(s + c) = sum_j g^(c)_j r_{s+j}, with response G(f) = sum_j g^(c)_j e^{2 pi i f (j - c) / fs}.
  std::vector<std::vector<double>> kernels;
};

// Everything both calibrators need for one sample rate and three SCS components.
struct KernelSet {
  CalibrationParams params;
  double sampleRateHz = 0.0;
  std::vector<double> window;  // w_j, length N: the paper's weighting function
  // u_j of the window-weighted spin fit, length N: w (params.fitWindow kKernelWindow, the paper's
  // coupling) or the fit window's own gaussian or Blackman (FitWindowKind).
  std::vector<double> fitWeight;
  // The fit span (params.fitSpan, docs/calibration.md 9): the comb c_m, m = -M..M (normalised to a
  // sum of 1; empty without a span) that combines the fit sums of windows k + m fitSpanStep into
  // window k's.
  std::vector<double> fitSpanTaps;
  int fitSpanStep = 1;  // S, windows
  // Windows an output waits for beyond its own: M S (0 without a span).
  int fitSpanDelay() const {
    return fitSpanTaps.empty() ? 0 : static_cast<int>(fitSpanTaps.size() / 2) * fitSpanStep;
  }
  // sum u_eff tau^2 / sum u_eff of the fit's effective weight (u, or u convolved with the span's
  // comb), tau in seconds from the window centre (SpinToneTracker).
  double fitMoment2 = 0.0;
  double windowFitMoment2 = 0.0;  // the same of u alone (the windows' own fits)
  std::array<ComponentKernel, 3> components;
};

// Checks coverage of each table over [f_cut, f_max] (core::ConfigError naming the file otherwise).
KernelSet designKernels(const CalibrationParams& params, double sampleRateHz,
                        const std::array<const TransferFunction*, 3>& tfs);

// The same, designed once per calibration: a process-wide cache keyed by the parameters, the rate
// and the tables' values (node for node, whatever their file names), so that spacecraft sharing a
// table set share one design. Entries live while a Calibration holds them. Thread-safe.
std::shared_ptr<const KernelSet> sharedKernels(const CalibrationParams& params, double sampleRateHz,
                                               const std::array<const TransferFunction*, 3>& tfs);
// Designs run by sharedKernels since the process started (for tests and the daemon's log).
std::uint64_t kernelDesignsRun();

// Least-squares designs kept on disk across runs (the FFTW wisdom's directory: the
// staff/kernels/ directory of $XDG_CACHE_HOME or ~/.cache), so that a second start designs
// nothing: sharedKernels reads <directory>/ls-<hash> before designing, and writes it (a temporary
// file renamed over it) after. A file holds the full key (the describe() of the parameters, the
// rate, the tables' values hash, kKernelCacheRevision) and a checksum of the taps: a file of
// another key, truncated or damaged, is ignored with a warning and replaced. Off (empty directory)
// unless set: the commands and staffd set it at start, tests choose their own.
struct KernelCacheSettings {
  std::string directory;                         // empty: no disk cache
  std::function<void(const std::string&)> warn;  // one line per ignored file (null: silent)
};
void setKernelCache(KernelCacheSettings settings);
// $XDG_CACHE_HOME/staff/kernels, else $HOME/.cache/staff/kernels; empty when neither is set.
std::string defaultKernelCacheDirectory();
// Bump when designLeastSquaresKernels changes its taps for the same inputs: older files are
// then ignored (as another key).
inline constexpr int kKernelCacheRevision = 1;
struct KernelCacheCounts {
  std::uint64_t loaded = 0, written = 0, ignored = 0;
};
KernelCacheCounts kernelCacheCounts();

}  // namespace staff::calibration
