// Welch spectra over intervals.
#include "pipeline/SpectraAccumulator.hpp"

#include <cmath>
#include <limits>

#include "core/Error.hpp"

namespace staff::pipeline {
namespace {
std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
  return a / b - ((a % b != 0 && a < 0) ? 1 : 0);
}
}  // namespace

SpectraAccumulator::SpectraAccumulator(const SpectraConfig& config)
    : config_(config),
      intervalNs_(static_cast<std::int64_t>(std::llround(config.intervalS * 1e9))) {
  STAFF_ASSERT(intervalNs_ > 0, "spectra interval must be positive");
}

SpectraAccumulator::~SpectraAccumulator() = default;

bool SpectraAccumulator::emit(core::Tt2000Ns end, std::vector<SpectrumResult>& out) {
  if (!psd_ || !open_ || psd_->segments() == 0) return false;  // not one Welch segment yet
  SpectrumResult r;
  r.start = start_;
  r.end = end;
  r.rate = *rate_;
  r.nfft = psd_->nfft();
  r.psd = psd_->take();
  out.push_back(std::move(r));
  return true;
}

void SpectraAccumulator::add(const CalibratedSample& s, std::vector<SpectrumResult>& out) {
  if (!rate_ || *rate_ != s.rate) {
    if (config_.tiling == SpectraTiling::kAlignedUtc && open_) emit(lastTime_, out);
    rate_ = s.rate;
    psd_ = std::make_unique<calibration::WelchPsd>(
        s.rate == core::BitRate::kNbr ? config_.nfftNbr : config_.nfftHbr,
        static_cast<double>(core::sampleRateHz(s.rate)));
    open_ = false;
  }
  const core::Tt2000Ns period = core::kNsPerSecond / core::sampleRateHz(s.rate);
  if (config_.tiling == SpectraTiling::kFromSegmentStart) {
    if (!open_) {
      open_ = true;
      start_ = s.time;
    } else if (s.time - start_ >= intervalNs_ && emit(s.time, out)) {
      start_ = s.time;  // consecutive spectra tile the time axis without holes
    }
  } else {
    const std::int64_t k = floorDiv(utc_.unixNs(s.time), intervalNs_);
    if (open_ && k != interval_) {
      emit(lastTime_ + period, out);
      psd_->reset();
      open_ = false;
    }
    if (!open_) {
      open_ = true;
      start_ = s.time;
      interval_ = k;
    }
    lastTime_ = s.time;
  }
  constexpr core::QualityFlags kNotForSpectra = core::kNoSpinFit | core::kNoSpinModel;
  if (s.flags & kNotForSpectra) {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    psd_->add({nan, nan, nan});
  } else {
    psd_->add({s.bSr2.x(), s.bSr2.y(), s.bSr2.z()});
  }
}

void SpectraAccumulator::endSegment(core::Tt2000Ns lastTime, std::vector<SpectrumResult>& out) {
  if (psd_) {
    const core::Tt2000Ns end = config_.tiling == SpectraTiling::kFromSegmentStart
                                   ? lastTime
                                   : lastTime_ + core::kNsPerSecond / core::sampleRateHz(*rate_);
    emit(end, out);
    psd_->reset();
  }
  open_ = false;
}

}  // namespace staff::pipeline
