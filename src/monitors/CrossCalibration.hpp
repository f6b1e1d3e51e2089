// CrossCalibration: the STAFF-FGM comparison of paper Sect. 9, live: the spin-plane DC field
// against FGM rotated into SR2 (9.2, 9.3.1-9.3.2), with 1 h / 24 h running statistics, and the
// waveforms in two bands (9.3.3-9.3.4; WaveformComparison).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/QualityFlags.hpp"
#include "monitors/FgmToSr2.hpp"
#include "monitors/MonitorTypes.hpp"
#include "monitors/WaveformComparison.hpp"
#include "monitors/WindowedStatistics.hpp"

namespace staff::monitors {

struct CrossCalibrationConfig {
  // FGM is averaged over [t - cadence/2, t + cadence/2) around each STAFF estimate at t: the DC
  // topic's cadence (output.dc_cadence_s), "re-sampling the data to obtain the same sample rate on
  // the two data sets" (paper 9.3.1).
  double cadenceS = 1.0;
  double minFgmCoverage = 0.8;  // FGM vectors present / expected (cadence / FGM period)
  // Paper 9.3.2, Fig. 19b: the relative difference is meaningless at very low B_perp.
  double minBPerpNt = 5.0;
  // "No flags": a STAFF estimate with one of these is not used (docs/calibration.md 8).
  core::QualityFlags rejectFlags = core::kBadInputMask | core::kEdge | core::kNoSpinFit |
                                   core::kSpinPhaseExtrapolated | core::kAttitudeMissing |
                                   core::kSpinPhaseSuspect | core::kFlaggedInWindow |
                                   core::kNoSpinModel;
  // "Stable spin": relative change of the spin period from the previous estimate at most this.
  double maxSpinPeriodChange = 1e-4;
  std::vector<double> windowsS = {3600.0, 86400.0};  // running statistics windows
  int binsPerWindow = 60;                            // WindowedStatistics resolution
  std::size_t fgmCapacity = 16384;     // FGM vectors held for the averages (12 min at 22.4 Hz)
  std::size_t pendingCapacity = 1024;  // STAFF estimates waiting for FGM to cover them
  double maxWaitS = 300.0;  // an estimate older than this (behind the newest) is given up on
  WaveformComparisonConfig waveform;

  void validate(const std::string& prefix = "monitors.xcal") const;  // core::ConfigError
};

// Why an estimate did or did not enter the statistics. Every estimate gets exactly one.
enum class DcVerdict : std::uint8_t {
  kSelected,      // used
  kStaffFlagged,  // a rejectFlags bit set
  kSpinUnstable,  // the spin period changed by more than maxSpinPeriodChange, or is not known
  kNoFgm,         // no FGM vector in its averaging interval (none came within maxWaitS)
  kFgmInvalid,    // an FGM vector there was flagged (NaN) or could not be rotated into SR2
  kFgmSparse,     // fewer FGM vectors than minFgmCoverage of those expected
  kLowBPerp,      // STAFF or FGM B_perp below minBPerpNt
  kDropped,       // pushed out of the pending queue (pendingCapacity) before FGM covered it
};
inline constexpr std::size_t kDcVerdictCount = 8;
const char* dcVerdictName(DcVerdict v);

// One STAFF estimate against the FGM average (paper 9.3.1). The values are filled whenever the
// FGM average exists, whatever the verdict.
struct DcComparison {
  core::Tt2000Ns time = 0;
  DcVerdict verdict = DcVerdict::kNoFgm;
  int fgmVectors = 0;  // valid FGM vectors averaged
  double staffBPerpNt = 0.0;
  double fgmBPerpNt = std::numeric_limits<double>::quiet_NaN();
  double ratio = std::numeric_limits<double>::quiet_NaN();  // B_perp STAFF / FGM
  // Paper 9.3.1: (B_STA - B_FGM) / ((B_STA + B_FGM) / 2).
  double relativeDifference = std::numeric_limits<double>::quiet_NaN();
  double staffPhaseDeg = 0.0;  // atan2(By, Bx) in SR2
  double fgmPhaseDeg = std::numeric_limits<double>::quiet_NaN();
  double phaseDifferenceDeg = std::numeric_limits<double>::quiet_NaN();  // STA - FGM, (-180, 180]
};

struct XcalStatistics {
  double windowS = 0.0;
  WindowSummary ratio;     // of DcComparison::ratio (or BandComparison::amplitudeRatio)
  WindowSummary phaseDeg;  // of phaseDifferenceDeg (or BandComparison::phaseDeg)
};

// Data flow: addFgm() rotates each FGM vector into SR2 at arrival (FgmToSr2, with the frames state
// known then) and keeps it; process() queues the STAFF DC estimates and outputs, in time order,
// those whose averaging interval FGM has passed (or that waited maxWaitS): the FGM vectors' spin
// plane components in [t - cadence/2, t + cadence/2) are averaged as a vector, B_perp = |mean| and
// phase = atan2 (paper 9.3.1), against STAFF's sqrt(Bx^2 + By^2) and atan2(By, Bx). Call process()
// with an empty input after addFgm() to release what the new FGM covers. Selected comparisons feed
// the running statistics of every window. The waveform part: addStaffWaveform() and the FGM SR2
// vectors go into a WaveformComparison; takeBands() hands its results out and feeds the band
// statistics (so they see the comparisons as they are taken).
//
// Stores: up to fgmCapacity rotated FGM vectors (ring; the oldest are dropped, counted, when full),
// up to pendingCapacity STAFF estimates, the statistics bins (windows x bins x 2 per quantity) and
// the waveform sums: all allocated at construction. Latency: an estimate is out once FGM reaches
// t + cadence/2. Not thread-safe: one instance per spacecraft.
class CrossCalibration {
 public:
  explicit CrossCalibration(const CrossCalibrationConfig& config);

  struct FgmCounts {
    std::uint64_t accepted = 0;     // kept (their verdict may still be invalid: NaN, no attitude)
    std::uint64_t invalid = 0;      // FgmVerdict::kInvalid
    std::uint64_t noAttitude = 0;   // FgmVerdict::kNoAttitude
    std::uint64_t noSpinModel = 0;  // FgmVerdict::kNoSpinModel
    std::uint64_t outOfOrder = 0;   // not later than the previous vector: dropped
    std::uint64_t overflow = 0;     // pushed out of the full buffer before use
  };
  // FGM vectors of one packet (ICD 10), periodS its sample period.
  void addFgm(std::span<const FgmVector> in, double periodS, const FrameInputs& frames);
  // The STAFF SR2 waveform (for the band comparison), at its nominal rate.
  void addStaffWaveform(std::span<const Sr2Sample> in, double sampleRateHz);

  struct DcResult {
    std::size_t written = 0;  // comparisons written to out
    std::size_t pending = 0;  // estimates still waiting (for FGM, or for room in out)
  };
  DcResult process(std::span<const StaffDcEstimate> in, std::span<DcComparison> out);
  // Band comparisons finished since the last call (at most out.size()); returns how many.
  std::size_t takeBands(std::span<BandComparison> out);
  // End of the streams: every pending estimate is decided with the FGM held, the waveform
  // intervals are closed.
  DcResult flush(std::span<DcComparison> out);
  // A replay seek (SpacecraftPipeline::seek; docs/science-monitors.md 6): after flush() has
  // decided every pending estimate with the FGM from before the jump and the bands have been
  // taken, the stream state starts afresh (the FGM held, the waveform sums, the spin period), so
  // that nothing after the jump is compared with FGM from before it. The running statistics stay,
  // but the first DC estimate (band comparison) decided after the jump that is not later than
  // the latest one counted restarts the DC (band) statistics: a seek back replays estimates they
  // already hold, which must not count twice.
  void seek();
  // Times the DC and band statistics restarted after a seek back.
  std::uint64_t statisticsRestarts() const { return statisticsRestarts_; }

  std::size_t windows() const { return config_.windowsS.size(); }
  XcalStatistics dcStatistics(std::size_t window) const;
  XcalStatistics bandStatistics(std::size_t band, std::size_t window) const;

  void reset();
  const CrossCalibrationConfig& config() const { return config_; }
  const FgmCounts& fgmCounts() const { return fgmCounts_; }
  std::uint64_t verdictCount(DcVerdict v) const { return verdicts_[static_cast<std::size_t>(v)]; }
  const WaveformComparison& waveform() const { return waveform_; }

 private:
  struct FgmEntry {
    core::Tt2000Ns time = 0;
    bool ok = false;          // rotated (verdict kOk)
    double x = 0.0, y = 0.0;  // spin-plane components in SR2
    double periodS = 0.0;
  };
  DcComparison evaluate(const StaffDcEstimate& e);
  void emit(const DcComparison& d);
  void prune();
  void restartStatistics(std::vector<WindowedStatistics>& a, std::vector<WindowedStatistics>& b);
  const FgmEntry& fgmAt(std::size_t i) const { return fgm_[(fgmHead_ + i) % fgm_.size()]; }

  CrossCalibrationConfig config_;  // validated settings
  std::int64_t halfNs_ = 0;        // cadence / 2 in ns
  std::int64_t maxWaitNs_ = 0;
  std::vector<FgmEntry> fgm_;  // ring of fgmCapacity
  std::size_t fgmHead_ = 0, fgmSize_ = 0;
  core::Tt2000Ns fgmLatest_ = INT64_MIN;  // latest FGM vector time
  std::vector<StaffDcEstimate> pending_;  // ring of pendingCapacity
  std::size_t pendingHead_ = 0, pendingSize_ = 0;
  core::Tt2000Ns staffLatest_ = INT64_MIN;  // latest STAFF estimate time queued
  double lastSpinPeriodS_ = std::numeric_limits<double>::quiet_NaN();  // previous estimate's
  std::vector<WindowedStatistics> ratio_, phase_;                      // per window (DC)
  std::vector<WindowedStatistics> bandRatio_, bandPhase_;              // per band x window
  WaveformComparison waveform_;
  FgmCounts fgmCounts_;
  std::array<std::uint64_t, kDcVerdictCount> verdicts_{};
  // Seeks: the latest times in the statistics, and whether the next decision is the first after
  // a seek (DC estimates and band comparisons apart).
  core::Tt2000Ns dcCountedLatest_ = INT64_MIN, bandCountedLatest_ = INT64_MIN;
  bool dcAfterSeek_ = false, bandAfterSeek_ = false;
  std::uint64_t statisticsRestarts_ = 0;
};

}  // namespace staff::monitors
