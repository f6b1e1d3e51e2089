// CrossCalibration: STAFF spin-plane DC field against FGM in SR2, running statistics.
#include "monitors/CrossCalibration.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::monitors {

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;

double wrapDeg(double d) {
  d = std::remainder(d, 360.0);  // [-180, 180]
  return d <= -180.0 ? d + 360.0 : d;
}
}  // namespace

const char* dcVerdictName(DcVerdict v) {
  switch (v) {
    case DcVerdict::kSelected:
      return "selected";
    case DcVerdict::kStaffFlagged:
      return "staff_flagged";
    case DcVerdict::kSpinUnstable:
      return "spin_unstable";
    case DcVerdict::kNoFgm:
      return "no_fgm";
    case DcVerdict::kFgmInvalid:
      return "fgm_invalid";
    case DcVerdict::kFgmSparse:
      return "fgm_sparse";
    case DcVerdict::kLowBPerp:
      return "low_b_perp";
    case DcVerdict::kDropped:
      return "dropped";
  }
  return "unknown";
}

void CrossCalibrationConfig::validate(const std::string& prefix) const {
  if (!(cadenceS >= 0.04 && cadenceS <= 600.0))
    throw core::ConfigError(prefix + ".cadence_s", "must be in [0.04, 600] s",
                            "use the DC topic's output.dc_cadence_s (1 s)");
  if (!(minFgmCoverage > 0.0 && minFgmCoverage <= 1.0))
    throw core::ConfigError(prefix + ".min_fgm_coverage", "must be in (0, 1]", "use 0.8");
  if (!(minBPerpNt >= 0.0 && std::isfinite(minBPerpNt)))
    throw core::ConfigError(prefix + ".min_b_perp_nt", "must be finite and >= 0",
                            "use 5 (paper Fig. 19: below a few nT the ratio is noise)");
  if (!(maxSpinPeriodChange > 0.0 && maxSpinPeriodChange < 1.0))
    throw core::ConfigError(prefix + ".max_spin_period_change", "must be in (0, 1)", "use 1e-4");
  if (windowsS.empty() || windowsS.size() > 8)
    throw core::ConfigError(prefix + ".windows_s", "must hold 1 to 8 windows", "use [3600, 86400]");
  for (std::size_t i = 0; i < windowsS.size(); ++i)
    if (!(windowsS[i] >= 60.0 && windowsS[i] <= 366.0 * 86400.0))
      throw core::ConfigError(prefix + ".windows_s[" + std::to_string(i) + "]",
                              "must be in [60 s, 366 days]", "use 3600 (1 h) or 86400 (24 h)");
  if (binsPerWindow < 1 || binsPerWindow > 3600)
    throw core::ConfigError(prefix + ".bins_per_window", "must be in [1, 3600]", "use 60");
  if (fgmCapacity < 64 || fgmCapacity > (1u << 24))
    throw core::ConfigError(prefix + ".fgm_capacity", "must be in [64, 16777216] vectors",
                            "use 16384 (12 min at 22.4 Hz)");
  if (pendingCapacity < 1 || pendingCapacity > (1u << 20))
    throw core::ConfigError(prefix + ".pending_capacity", "must be in [1, 1048576]", "use 1024");
  if (!(maxWaitS >= cadenceS && maxWaitS <= 86400.0))
    throw core::ConfigError(prefix + ".max_wait_s", "must be in [cadence_s, 86400] s",
                            "use 300: FGM later than 5 min behind STAFF is not waited for");
  waveform.validate(prefix + ".waveform");
}

CrossCalibration::CrossCalibration(const CrossCalibrationConfig& config)
    : config_((config.validate(), config)), waveform_(config.waveform) {
  halfNs_ = static_cast<std::int64_t>(std::llround(config_.cadenceS * 0.5e9));
  maxWaitNs_ = static_cast<std::int64_t>(std::llround(config_.maxWaitS * 1e9));
  fgm_.assign(config_.fgmCapacity, FgmEntry{});
  pending_.assign(config_.pendingCapacity, StaffDcEstimate{});
  for (std::size_t w = 0; w < config_.windowsS.size(); ++w) {
    const std::string field = "monitors.xcal.windows_s[" + std::to_string(w) + "]";
    ratio_.emplace_back(config_.windowsS[w], config_.binsPerWindow, field);
    phase_.emplace_back(config_.windowsS[w], config_.binsPerWindow, field);
  }
  for (std::size_t b = 0; b < config_.waveform.bands.size(); ++b) {
    for (std::size_t w = 0; w < config_.windowsS.size(); ++w) {
      const std::string field = "monitors.xcal.windows_s[" + std::to_string(w) + "]";
      bandRatio_.emplace_back(config_.windowsS[w], config_.binsPerWindow, field);
      bandPhase_.emplace_back(config_.windowsS[w], config_.binsPerWindow, field);
    }
  }
}

void CrossCalibration::reset() {
  fgmHead_ = fgmSize_ = 0;
  fgmLatest_ = INT64_MIN;
  pendingHead_ = pendingSize_ = 0;
  staffLatest_ = INT64_MIN;
  lastSpinPeriodS_ = std::numeric_limits<double>::quiet_NaN();
  for (auto* v : {&ratio_, &phase_, &bandRatio_, &bandPhase_})
    for (WindowedStatistics& s : *v) s.reset();
  waveform_.reset();
  fgmCounts_ = {};
  verdicts_ = {};
  dcCountedLatest_ = bandCountedLatest_ = INT64_MIN;
  dcAfterSeek_ = bandAfterSeek_ = false;
  statisticsRestarts_ = 0;
}

void CrossCalibration::seek() {
  fgmHead_ = fgmSize_ = 0;
  fgmLatest_ = INT64_MIN;
  pendingHead_ = pendingSize_ = 0;  // flush() has decided them
  staffLatest_ = INT64_MIN;
  lastSpinPeriodS_ = std::numeric_limits<double>::quiet_NaN();
  waveform_.reset();
  dcAfterSeek_ = bandAfterSeek_ = true;
}

void CrossCalibration::restartStatistics(std::vector<WindowedStatistics>& a,
                                         std::vector<WindowedStatistics>& b) {
  for (auto* v : {&a, &b})
    for (WindowedStatistics& s : *v) s.reset();
  ++statisticsRestarts_;
}

void CrossCalibration::addFgm(std::span<const FgmVector> in, double periodS,
                              const FrameInputs& frames) {
  for (const FgmVector& v : in) {
    if (fgmLatest_ != INT64_MIN && v.time <= fgmLatest_) {
      ++fgmCounts_.outOfOrder;
      continue;
    }
    fgmLatest_ = v.time;
    const FgmSr2 r = fgmToSr2(v, frames);
    switch (r.verdict) {
      case FgmVerdict::kOk:
        break;
      case FgmVerdict::kInvalid:
        ++fgmCounts_.invalid;
        break;
      case FgmVerdict::kNoAttitude:
        ++fgmCounts_.noAttitude;
        break;
      case FgmVerdict::kNoSpinModel:
        ++fgmCounts_.noSpinModel;
        break;
    }
    ++fgmCounts_.accepted;
    if (fgmSize_ == fgm_.size()) {  // full: the oldest goes
      fgmHead_ = (fgmHead_ + 1) % fgm_.size();
      --fgmSize_;
      ++fgmCounts_.overflow;
    }
    FgmEntry& e = fgm_[(fgmHead_ + fgmSize_) % fgm_.size()];
    ++fgmSize_;
    e.time = v.time;
    e.ok = r.verdict == FgmVerdict::kOk;
    e.x = r.spinPlane.x();
    e.y = r.spinPlane.y();
    e.periodS = periodS;
    // The whole SR2 vector for the waveform bands (NaN when it could not be rotated).
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    waveform_.addFgm(v.time, e.ok ? r.b : core::Vec3<core::frame::Sr2>(nan, nan, nan), periodS);
  }
}

void CrossCalibration::addStaffWaveform(std::span<const Sr2Sample> in, double sampleRateHz) {
  waveform_.addStaff(in, sampleRateHz);
}

DcComparison CrossCalibration::evaluate(const StaffDcEstimate& e) {
  DcComparison d;
  d.time = e.time;
  d.staffBPerpNt = std::hypot(e.bxSr2Nt, e.bySr2Nt);
  d.staffPhaseDeg = std::atan2(e.bySr2Nt, e.bxSr2Nt) * kDeg;
  // FGM in [t - cadence/2, t + cadence/2): the ring is in time order.
  const core::Tt2000Ns lo = e.time - halfNs_, hi = e.time + halfNs_;
  double sx = 0.0, sy = 0.0, period = 0.0;
  int n = 0;
  bool invalid = false;
  for (std::size_t i = 0; i < fgmSize_; ++i) {
    const FgmEntry& f = fgmAt(i);
    if (f.time < lo) continue;
    if (f.time >= hi) break;
    if (!f.ok) {
      invalid = true;
      continue;
    }
    sx += f.x;
    sy += f.y;
    period = f.periodS;
    ++n;
  }
  d.fgmVectors = n;
  if (n > 0) {
    sx /= n;
    sy /= n;
    d.fgmBPerpNt = std::hypot(sx, sy);
    d.fgmPhaseDeg = std::atan2(sy, sx) * kDeg;
    d.ratio = d.staffBPerpNt / d.fgmBPerpNt;
    d.relativeDifference =
        (d.staffBPerpNt - d.fgmBPerpNt) / (0.5 * (d.staffBPerpNt + d.fgmBPerpNt));
    d.phaseDifferenceDeg = wrapDeg(d.staffPhaseDeg - d.fgmPhaseDeg);
  }
  const double previous = lastSpinPeriodS_;
  lastSpinPeriodS_ = e.spinPeriodS;
  const bool spinKnown = std::isfinite(e.spinPeriodS) && e.spinPeriodS > 0.0;
  const bool spinStable =
      spinKnown && std::isfinite(previous) &&
      std::abs(e.spinPeriodS - previous) <= config_.maxSpinPeriodChange * e.spinPeriodS;
  if (e.flags & config_.rejectFlags) {
    d.verdict = DcVerdict::kStaffFlagged;
  } else if (!spinStable) {
    d.verdict = DcVerdict::kSpinUnstable;
  } else if (invalid) {
    d.verdict = DcVerdict::kFgmInvalid;
  } else if (n == 0) {
    d.verdict = DcVerdict::kNoFgm;
  } else if (n < config_.minFgmCoverage * config_.cadenceS / period) {
    d.verdict = DcVerdict::kFgmSparse;
  } else if (d.staffBPerpNt < config_.minBPerpNt || d.fgmBPerpNt < config_.minBPerpNt) {
    d.verdict = DcVerdict::kLowBPerp;
  } else {
    d.verdict = DcVerdict::kSelected;
  }
  return d;
}

void CrossCalibration::emit(const DcComparison& d) {
  ++verdicts_[static_cast<std::size_t>(d.verdict)];
  if (dcAfterSeek_) {
    dcAfterSeek_ = false;
    if (dcCountedLatest_ != INT64_MIN && d.time <= dcCountedLatest_) {
      restartStatistics(ratio_, phase_);
      dcCountedLatest_ = INT64_MIN;
    }
  }
  if (d.verdict != DcVerdict::kSelected) return;
  dcCountedLatest_ = std::max(dcCountedLatest_, d.time);
  for (std::size_t w = 0; w < ratio_.size(); ++w) {
    ratio_[w].add(d.time, d.ratio);
    phase_[w].add(d.time, d.phaseDifferenceDeg);
  }
}

void CrossCalibration::prune() {
  // FGM older than every estimate still to come is of no use: the next estimate is not earlier
  // than the oldest pending one, or than the latest queued.
  core::Tt2000Ns keepFrom = pendingSize_ > 0 ? pending_[pendingHead_].time : staffLatest_;
  if (keepFrom == INT64_MIN) return;
  keepFrom -= halfNs_;
  while (fgmSize_ > 0 && fgm_[fgmHead_].time < keepFrom) {
    fgmHead_ = (fgmHead_ + 1) % fgm_.size();
    --fgmSize_;
  }
}

CrossCalibration::DcResult CrossCalibration::process(std::span<const StaffDcEstimate> in,
                                                     std::span<DcComparison> out) {
  DcResult r;
  std::size_t next = 0;  // next input to queue
  auto release = [&](bool force) {
    while (pendingSize_ > 0 && r.written < out.size()) {
      const StaffDcEstimate& p = pending_[pendingHead_];
      const bool covered = fgmLatest_ != INT64_MIN && fgmLatest_ >= p.time + halfNs_;
      const bool waitedOut = staffLatest_ - p.time > maxWaitNs_;
      if (!(covered || waitedOut || force)) break;
      const DcComparison d = evaluate(p);
      emit(d);
      out[r.written++] = d;
      pendingHead_ = (pendingHead_ + 1) % pending_.size();
      --pendingSize_;
    }
  };
  for (; next < in.size(); ++next) {
    const StaffDcEstimate& e = in[next];
    if (pendingSize_ == pending_.size()) {
      release(false);
      if (pendingSize_ == pending_.size()) {  // nothing released: the oldest is given up
        ++verdicts_[static_cast<std::size_t>(DcVerdict::kDropped)];
        pendingHead_ = (pendingHead_ + 1) % pending_.size();
        --pendingSize_;
      }
    }
    pending_[(pendingHead_ + pendingSize_) % pending_.size()] = e;
    ++pendingSize_;
    staffLatest_ = std::max(staffLatest_, e.time);
  }
  release(false);
  prune();
  r.pending = pendingSize_;
  return r;
}

CrossCalibration::DcResult CrossCalibration::flush(std::span<DcComparison> out) {
  DcResult r;
  while (pendingSize_ > 0 && r.written < out.size()) {
    const DcComparison d = evaluate(pending_[pendingHead_]);
    emit(d);
    out[r.written++] = d;
    pendingHead_ = (pendingHead_ + 1) % pending_.size();
    --pendingSize_;
  }
  waveform_.flush();
  r.pending = pendingSize_;
  return r;
}

std::size_t CrossCalibration::takeBands(std::span<BandComparison> out) {
  const std::size_t n = waveform_.take(out);
  const std::size_t windows = config_.windowsS.size();
  for (std::size_t i = 0; i < n; ++i) {
    const BandComparison& b = out[i];
    if (bandAfterSeek_) {
      bandAfterSeek_ = false;
      if (bandCountedLatest_ != INT64_MIN && b.intervalStart <= bandCountedLatest_) {
        restartStatistics(bandRatio_, bandPhase_);
        bandCountedLatest_ = INT64_MIN;
      }
    }
    if (b.verdict != BandVerdict::kCompared) continue;
    bandCountedLatest_ = std::max(bandCountedLatest_, b.intervalStart);
    for (std::size_t w = 0; w < windows; ++w) {
      const std::size_t k = static_cast<std::size_t>(b.band) * windows + w;
      bandRatio_[k].add(b.intervalStart, b.amplitudeRatio);
      bandPhase_[k].add(b.intervalStart, b.phaseDeg);
    }
  }
  return n;
}

XcalStatistics CrossCalibration::dcStatistics(std::size_t window) const {
  STAFF_ASSERT(window < ratio_.size(), "a configured statistics window");
  return {config_.windowsS[window], ratio_[window].summary(), phase_[window].summary()};
}

XcalStatistics CrossCalibration::bandStatistics(std::size_t band, std::size_t window) const {
  const std::size_t windows = config_.windowsS.size();
  STAFF_ASSERT(band < config_.waveform.bands.size() && window < windows,
               "a configured band and window");
  const std::size_t k = band * windows + window;
  return {config_.windowsS[window], bandRatio_[k].summary(), bandPhase_[k].summary()};
}

}  // namespace staff::monitors
