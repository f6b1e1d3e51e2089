// Welch spectra of the SR2 waveform over intervals: the spectra topic of staffd and the batch
// spectrogram of product files (`staff calibrate --spectra`), one code path for both.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "calibration/WelchPsd.hpp"
#include "core/Time.hpp"
#include "pipeline/PipelineTypes.hpp"

namespace staff::pipeline {

// How the intervals lie on the time axis.
enum class SpectraTiling {
  // Live (the spectra topic): an interval starts at a segment's first sample and at the sample
  // that ends the previous one (>= interval later, once a Welch segment is complete), so that
  // consecutive spectra tile the time axis without holes; Welch segments run on across intervals.
  kFromSegmentStart,
  // Batch: intervals are the multiples of the interval in UTC (k I <= Unix time < (k+1) I), each
  // computed from its own samples only (Welch restarts at each interval). A spectrum then depends
  // only on the samples of its interval, not on where the input started, so that the day files of
  // a reprocessing hold the spectra of one run over the whole span.
  kAlignedUtc,
};

struct SpectraConfig {
  double intervalS = 4.0;
  int nfftNbr = 256;   // Welch segment length at 25 Hz
  int nfftHbr = 1024;  // at 450 Hz
  SpectraTiling tiling = SpectraTiling::kFromSegmentStart;
};

struct SpectrumResult {
  core::Tt2000Ns start = 0;  // live: interval start; batch: first sample of the interval
  core::Tt2000Ns end = 0;    // live: the next interval's start; batch: last sample + one period
  core::BitRate rate = core::BitRate::kNbr;
  int nfft = 0;
  calibration::WelchPsd::Result psd;  // frequencies, three PSDs (nT^2/Hz), segments averaged
};

// Stores the Welch accumulator of the current rate and the current interval's start. Samples whose
// spin tone was not removed (kNoSpinFit) or not despun (kNoSpinModel) would put the spin-plane DC
// field into the spectrum: the Welch segments containing them are left out (docs/topics.md).
// Not thread-safe: one per spacecraft.
class SpectraAccumulator {
 public:
  explicit SpectraAccumulator(const SpectraConfig& config);
  ~SpectraAccumulator();

  // One sample in time order; appends a spectrum that it completes.
  void add(const CalibratedSample& s, std::vector<SpectrumResult>& out);
  // A segment ended; `lastTime` is the time of its last sample added (live: the interval's end).
  void endSegment(core::Tt2000Ns lastTime, std::vector<SpectrumResult>& out);
  std::optional<core::BitRate> rate() const { return rate_; }

 private:
  bool emit(core::Tt2000Ns end,
            std::vector<SpectrumResult>& out);  // false: no complete Welch segment

  SpectraConfig config_;
  std::int64_t intervalNs_;                     // config_.intervalS in ns
  std::optional<core::BitRate> rate_;           // rate of the accumulator
  std::unique_ptr<calibration::WelchPsd> psd_;  // for rate_
  bool open_ = false;                           // an interval has started
  core::Tt2000Ns start_ = 0;                    // its start (see SpectrumResult::start)
  core::Tt2000Ns lastTime_ = 0;                 // batch: time of the last sample added
  std::int64_t interval_ = 0;                   // batch: index k of the open interval
  core::UtcConverter utc_;                      // batch: Unix time of each sample
};

}  // namespace staff::pipeline
