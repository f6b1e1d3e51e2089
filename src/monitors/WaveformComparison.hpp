// WaveformComparison: STAFF and FGM waveforms in SR2 compared in frequency bands (around 1 Hz and
// 6 Hz, paper 9.3.3-9.3.4 and 9.4.2-9.4.3): amplitude ratio and phase difference where both have
// signal.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/QualityFlags.hpp"
#include "core/Time.hpp"
#include "core/Vec3.hpp"
#include "monitors/MonitorTypes.hpp"

namespace staff::monitors {

struct ComparisonBand {
  double lowHz = 0.5;
  double highHz = 1.5;
};

struct WaveformComparisonConfig {
  // Paper 9.4.2: the 1 Hz event spreads over 0.5-1.5 Hz; 9.4.3: the 6 Hz one over 4.5-6.5 Hz (its
  // second peak at 7.75 Hz is below FGM's sensitivity).
  std::vector<ComparisonBand> bands = {{0.5, 1.5}, {4.5, 7.5}};
  double intervalS = 60.0;  // analysis interval, aligned to multiples of it in TT2000
  // A frequency bin is used when both instruments' PSD (sum of the three components) exceeds
  // this: "where both have signal". The default is 10 x a fluxgate noise floor of 10 pT/sqrt(Hz).
  double minPsdNt2PerHz = 1e-3;
  int minBins = 3;            // bins with signal a band needs for a comparison
  double minCoverage = 0.95;  // fraction of the interval each instrument must cover with valid data
  // STAFF samples with one of these flags (or NaN) are invalid: the interval is then covered less.
  core::QualityFlags staffRejectFlags = core::kBadInputMask | core::kEdge | core::kNoSpinFit |
                                        core::kSpinPhaseExtrapolated | core::kAttitudeMissing |
                                        core::kSpinPhaseSuspect | core::kFlaggedInWindow |
                                        core::kNoSpinModel;
  int maxPendingIntervals = 4;  // finished intervals one instrument may be ahead of the other

  void validate(const std::string& prefix = "monitors.xcal.waveform") const;  // core::ConfigError
};

enum class BandVerdict : std::uint8_t {
  kCompared,       // ratio and phase computed
  kNoSignal,       // fewer than minBins bins where both have signal
  kStaffCoverage,  // STAFF's valid data covered less than minCoverage of the interval
  kFgmCoverage,    // the same for FGM
};
const char* bandVerdictName(BandVerdict v);

struct BandComparison {
  core::Tt2000Ns intervalStart = 0;
  core::Tt2000Ns intervalEnd = 0;
  int band = 0;  // index into the configuration's bands
  BandVerdict verdict = BandVerdict::kNoSignal;
  int binsWithSignal = 0;
  double amplitudeRatio = std::numeric_limits<double>::quiet_NaN();  // STAFF / FGM
  double phaseDeg = std::numeric_limits<double>::quiet_NaN();        // > 0: FGM lags STAFF
  double coherence = std::numeric_limits<double>::quiet_NaN();  // |sum X_s X_f*| / sqrt(P_s P_f)
  double staffPsdNt2PerHz = 0.0;  // mean over the bins used (0 when none)
  double fgmPsdNt2PerHz = 0.0;
};

// Per instrument and interval [t0, t0 + T), with a Hann window w(t) = 0.5 - 0.5 cos(2 pi (t -
// t0)/T) evaluated at each sample's own time (the two instruments sample differently: 25 or 450 Hz
// against the FGM rate), the windowed Fourier transform at f_j = j / T of each SR2 component minus
// its window-weighted mean, as a sum over the valid samples:
//   X_c(f_j) = sum_n w(t_n) (x_c(t_n) - m_c) e^{-2 pi i f_j (t_n - t0)} dt_n,   dt_n = the sample
//   period, P(f_j) = 2 sum_c |X_c(f_j)|^2 / sum_n w(t_n)^2 dt_n   (one-sided, nT^2/Hz),
// so both estimate the same continuous transform and the same PSD. In each band, over the bins
// where both P exceed minPsdNt2PerHz: amplitude ratio sqrt(sum P_staff / sum P_fgm) and phase
// arg(sum_j sum_c X_staff X_fgm*) (a timing offset tau of FGM behind STAFF gives +360 f tau deg).
// Comparing in SR2 (the despun frame) needs no resampling; the spin-plane DC field's own comparison
// is CrossCalibration's.
//
// Above 4 x the highest band edge (HBR: 450 Hz against 7.5 Hz) STAFF is first low-passed and
// decimated by D = floor(rate / (4 f_max)) (450 Hz: D = 15, 30 Hz out): a linear-phase Kaiser FIR
// (cutoff rate / 2D, >= 80 dB above rate / D - f_max, so nothing aliases into a band; 151 taps at
// 450 Hz), each output stamped with its centre tap's time (no delay) and summed with dt = D / rate,
// and each bin's sums divided by the filter's response at f_j (so the passband's ripple, < 1e-4,
// is not in the ratio either). A flagged or non-finite sample, a time step off the rate's period by
// more than half a period, or a new rate restarts the filter: the interval then misses the
// filter's length (0.33 s at 450 Hz) more than the invalid samples themselves.
//
// Stores per instrument the open interval's sums (bands x bins x 3 complex; 242 bins by default)
// and up to maxPendingIntervals finished ones waiting for the other instrument (older ones are
// dropped, counted unmatched), and the comparisons not yet taken (at most bands x
// (maxPendingIntervals + 1), the oldest dropped and counted); all allocated at construction, the
// decimation filter at the first STAFF sample of a new rate.
// Samples of each instrument must come in time order. Not thread-safe.
class WaveformComparison {
 public:
  explicit WaveformComparison(const WaveformComparisonConfig& config);

  // STAFF SR2 samples at sampleRateHz (the rate's nominal 25 or 450 Hz).
  void addStaff(std::span<const Sr2Sample> in, double sampleRateHz);
  // FGM vectors already in SR2 (FgmToSr2: FgmSr2::b; NaN = invalid), at the FGM period.
  void addFgm(core::Tt2000Ns time, const core::Vec3<core::frame::Sr2>& b, double periodS);

  // Writes the comparisons of intervals both instruments have finished, at most out.size() (the
  // rest stay for the next call); returns how many. One per band and interval.
  std::size_t take(std::span<BandComparison> out);
  // End of both streams: the open intervals are finished (and compared when both have one).
  void flush();

  void reset();
  const WaveformComparisonConfig& config() const { return config_; }
  std::uint64_t intervalsCompared() const { return compared_; }
  std::uint64_t intervalsUnmatched() const {
    return unmatched_;
  }  // finished by one instrument only
  std::uint64_t comparisonsDropped() const { return readyDropped_; }  // not taken in time

 private:
  struct Sums {
    std::int64_t interval = 0;            // interval index: t0 = interval * T
    double covered = 0.0;                 // sum of dt over valid samples, s
    double sumW = 0.0, sumW2 = 0.0;       // sum w dt, sum w^2 dt
    std::array<double, 3> sumWx{};        // sum w x_c dt
    std::vector<std::complex<double>> a;  // per bin (bands concatenated) x 3: sum w x_c dt e^{-iwt}
    std::vector<std::complex<double>> e;  // per bin: sum w dt e^{-i w t}
  };
  struct Instrument {
    std::vector<Sums> pool;  // maxPendingIntervals + 1 Sums, sized at construction
    int open = -1;           // pool index of the interval being filled, -1: none
    std::vector<int> done;   // pool indices of finished intervals, oldest first
    std::vector<int> free;   // unused pool indices
  };
  void initInstrument(Instrument& in) const;
  // gain: per bin, the factor on this sample's terms (binGain_ or unitGain_).
  void add(Instrument& in, core::Tt2000Ns t, const Eigen::Vector3d& x, double dtS, bool valid,
           const std::vector<double>& gain);
  void finishOpen(Instrument& in);
  void match();
  void compare(const Sums& staff, const Sums& fgm);
  void release(Instrument& in, std::size_t doneIndex);
  void designDecimator(double sampleRateHz);
  void addStaffSample(const Sr2Sample& s, double sampleRateHz);

  WaveformComparisonConfig config_;  // validated settings
  std::int64_t intervalNs_ = 0;      // T in ns
  double intervalS_ = 0.0;           // T in s
  std::vector<int> bandFirstBin_;    // per band, first j (f_j = j / T >= lowHz)
  std::vector<int> bandBins_;        // per band, number of bins
  std::vector<int> bandOffset_;      // per band, its first bin's position in Sums::e
  int totalBins_ = 0;                // sum of bandBins_
  // STAFF decimation (see above), designed for decimRateHz_; decimFactor_ 1: none.
  double decimRateHz_ = 0.0;
  int decimFactor_ = 1;
  std::vector<double> taps_;                  // L (odd) taps, sum 1
  std::vector<double> binGain_;               // per bin: 1 / the filter's response at f_j
  std::vector<double> unitGain_;              // per bin: 1 (no decimation, FGM)
  std::array<std::vector<double>, 3> histX_;  // per component, the last L inputs, stored twice
  std::vector<core::Tt2000Ns> histT_;         // their times, stored twice
  int decimPos_ = 0;                          // next write position in [0, L)
  int decimFill_ = 0;                         // inputs since the filter's (re)start, up to L
  int decimPhase_ = 0;                        // inputs since the last output
  core::Tt2000Ns decimLastT_ = 0;             // the last input's time
  Instrument staff_, fgm_;
  std::vector<BandComparison> ready_;  // comparisons not yet taken, capacity fixed
  std::uint64_t compared_ = 0, unmatched_ = 0, readyDropped_ = 0;
};

}  // namespace staff::monitors
