// MonitorStage: the monitors on one spacecraft's pipeline (docs/science-monitors.md, "Batch").
#include "monitors/MonitorStage.hpp"

#include <cmath>
#include <variant>

#include "core/Error.hpp"

namespace staff::monitors {

bool NoiseResult::anyFlag() const {
  if (!lines.empty()) return true;
  for (const NoiseBandResult& b : bands)
    if (b.flags) return true;
  return false;
}

void MonitorStageConfig::validate(const std::string& prefix) const {
  xcal.validate(prefix + ".xcal");
  spectral.validate(prefix + ".spectral_matrix");
  polarisation.validate(prefix + ".polarisation");
  if (noiseNbr.rate != core::BitRate::kNbr || noiseHbr.rate != core::BitRate::kHbr)
    throw core::ConfigError(prefix + ".noise", "the NBR and HBR monitors' rates are swapped",
                            "set noiseNbr.rate NBR and noiseHbr.rate HBR");
  noiseNbr.validate(prefix + ".noise");
  noiseHbr.validate(prefix + ".noise");
  if (noiseEnabled &&
      !(noiseSpectra.intervalS > 0.0 && noiseSpectra.intervalS <= noiseNbr.intervalS &&
        noiseSpectra.intervalS <= noiseHbr.intervalS))
    throw core::ConfigError(prefix + ".noise.interval_s",
                            "must be at least the PSD interval (output.spectra_interval_s)",
                            "use 60 (s, the default)");
  if (fgmB0Capacity < 16)
    throw core::ConfigError(prefix + ".fgm_b0_capacity", "must be at least 16 vectors",
                            "leave it at 8192 (6 min at 22.4 Hz)");
}

namespace {
SensitivityCurve builtInCurve() {
  return SensitivityCurve(deriveSensitivityTable(), "the built-in sensitivity model");
}
}  // namespace

MonitorStage::MonitorStage(const MonitorStageConfig& config, std::optional<SensitivityCurve> curve)
    : config_((config.validate(), config)),
      xcal_(config.xcal),
      spectral_(config.spectral),
      svd_(config.polarisation),
      cadenceNs_(static_cast<std::int64_t>(std::llround(config.xcal.cadenceS * 1e9))),
      dcOut_(config.xcal.pendingCapacity),
      bandOut_(64),
      b0Ring_(config.fgmB0Capacity),
      noiseAccumulator_(config.noiseSpectra),
      noiseNbr_(config.noiseNbr, curve ? *curve : builtInCurve()),
      noiseHbr_(config.noiseHbr, curve ? *curve : builtInCurve()) {
  fgm_.reserve(telemetry::kMaxFgmVectorsPerPacket);
}

void MonitorStage::push(const telemetry::FrontEndItem& item,
                        const pipeline::SpacecraftPipeline& p) {
  if (const auto* a = std::get_if<telemetry::AttitudePacket>(&item)) {
    attitude_.add(a->time, a->raDeg, a->decDeg);
    return;
  }
  const auto* f = std::get_if<telemetry::FgmPacket>(&item);
  if (!f || !(config_.xcalEnabled || config_.wavesEnabled)) return;
  ++counts_.fgmPackets;
  counts_.fgmVectors += f->n;
  fgm_.clear();
  const FrameInputs fr = frames(p);
  for (int k = 0; k < f->n; ++k) {
    const auto& b = f->b[static_cast<std::size_t>(k)];
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const bool ok = telemetry::FgmPacket::valid(b);
    FgmVector v{f->vectorTime(k),
                core::Vec3<core::frame::Gse>(ok ? b[0] : nan, ok ? b[1] : nan, ok ? b[2] : nan)};
    fgm_.push_back(v);
    if (!config_.wavesEnabled) continue;
    const FgmSr2 s = fgmToSr2(v, fr);
    if (s.verdict != FgmVerdict::kOk) continue;
    if (b0Size_ == b0Ring_.size()) {
      b0Head_ = (b0Head_ + 1) % b0Ring_.size();
      --b0Size_;
      ++counts_.b0Overflow;
    }
    b0Ring_[(b0Head_ + b0Size_) % b0Ring_.size()] = {v.time, s.b.v};
    ++b0Size_;
  }
  if (config_.xcalEnabled) xcal_.addFgm(fgm_, 1e-6 * f->periodUs, fr);
}

void MonitorStage::takeXcal(std::size_t written, MonitorStageOutput& result) {
  result.dc.insert(result.dc.end(), dcOut_.begin(),
                   dcOut_.begin() + static_cast<std::ptrdiff_t>(written));
  for (std::size_t n; (n = xcal_.takeBands(bandOut_)) > 0;)
    result.bands.insert(result.bands.end(), bandOut_.begin(),
                        bandOut_.begin() + static_cast<std::ptrdiff_t>(n));
}

void MonitorStage::cell(const SpectralMatrix::Cell& c, MonitorStageOutput& result) {
  if (!c.valid) {
    ++counts_.cellsInvalid;
    return;
  }
  // B0: the mean of the FGM vectors (SR2) inside the cell; older vectors are not needed again.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  while (b0Size_ > 0 && b0Ring_[b0Head_].first < c.start) {
    b0Head_ = (b0Head_ + 1) % b0Ring_.size();
    --b0Size_;
  }
  for (std::size_t i = 0; i < b0Size_; ++i) {
    const auto& [t, b] = b0Ring_[(b0Head_ + i) % b0Ring_.size()];
    if (t >= c.end) break;
    sum += b;
    ++n;
  }
  PolarisationCell out;
  out.start = c.start;
  out.end = c.end;
  out.binHz = c.binHz;
  out.haveB0 = n > 0;
  if (n > 0)
    out.b0Sr2 = sum / n;
  else
    ++counts_.cellsWithoutB0;
  PolarisationGeometry g;
  if (n > 0) g.b0 = core::Vec3<core::frame::Sr2>(out.b0Sr2);
  g.sun = sunDirectionSr2(attitude_, (c.start + c.end) / 2);
  out.bins.resize(c.matrices.size());
  svd_.process(c.matrices, c.binHz, g, out.bins);
  result.cells.push_back(std::move(out));
}

void MonitorStage::takeNoise(NoiseFloorMonitor& m, core::BitRate rate, MonitorStageOutput& result) {
  const NoiseInterval& i = m.interval();
  NoiseResult r;
  r.rate = rate;
  r.start = i.start;
  r.end = i.end;
  r.frames = i.frames;
  r.segments = i.segments;
  r.bandLimits = m.config().bands;
  r.bands.assign(i.bands.begin(), i.bands.end());
  r.lines.assign(i.lines.begin(), i.lines.end());
  r.linesDropped = i.linesDropped;
  ++counts_.noiseIntervals;
  if (r.anyFlag()) ++counts_.noiseFlagged;
  counts_.noiseLines += r.lines.size();
  counts_.noiseLinesDropped += static_cast<std::uint64_t>(r.linesDropped);
  result.noise.push_back(std::move(r));
}

// The Welch spectra completed so far into the monitor of their rate.
void MonitorStage::noiseSpectra(MonitorStageOutput& result) {
  for (const pipeline::SpectrumResult& s : spectraDone_) {
    NoiseFloorMonitor& m = s.rate == core::BitRate::kNbr ? noiseNbr_ : noiseHbr_;
    PsdFrame f;
    f.start = s.start;
    f.end = s.end;
    f.binHz = s.psd.frequencyHz.size() > 1 ? s.psd.frequencyHz[1] - s.psd.frequencyHz[0] : 0.0;
    for (int c = 0; c < 3; ++c) f.psd[c] = s.psd.psd[static_cast<std::size_t>(c)];
    f.segments = s.psd.segments;
    f.spinPeriodS = lastSpinPeriodS_;
    if (m.process(f).intervalReady) takeNoise(m, s.rate, result);
  }
  spectraDone_.clear();
}

void MonitorStage::noiseSample(const pipeline::CalibratedSample& s, MonitorStageOutput& result) {
  if (std::isfinite(s.spinPeriodS) && s.spinPeriodS > 0.0) lastSpinPeriodS_ = s.spinPeriodS;
  noiseAccumulator_.add(s, spectraDone_);
  lastSampleTime_ = s.time;
  haveSample_ = true;
  if (!spectraDone_.empty()) noiseSpectra(result);
}

void MonitorStage::process(const pipeline::PipelineOutput& out,
                           const pipeline::SpacecraftPipeline& p, MonitorStageOutput& result) {
  if (config_.noiseEnabled) {
    // The PSDs as the spectra topic makes them: a segment end closes the interval (MessageBuilder).
    std::size_t si = 0;
    for (const pipeline::PipelineEvent& e : out.events) {
      if (e.kind != pipeline::EventKind::kSegmentEnd) continue;
      for (;
           si < out.samples.size() && out.samples[si].sampleIndex < e.firstSampleIndex + e.samples;
           ++si)
        noiseSample(out.samples[si], result);
      noiseAccumulator_.endSegment(haveSample_ ? lastSampleTime_ : e.time, spectraDone_);
      noiseSpectra(result);
    }
    for (; si < out.samples.size(); ++si) noiseSample(out.samples[si], result);
  }
  if (!config_.xcalEnabled && !config_.wavesEnabled) return;
  dc_.clear();
  wf_.clear();
  const double fs = config_.spectral.sampleRateHz;
  double wfRate = 0.0;
  auto flushWaveform = [&] {
    if (wf_.empty()) return;
    if (config_.xcalEnabled) xcal_.addStaffWaveform(wf_, wfRate);
    if (config_.wavesEnabled && wfRate == fs) {
      std::span<const Sr2Sample> rest(wf_);
      while (!rest.empty()) {
        const auto r = spectral_.process(rest);
        rest = rest.subspan(r.consumed);
        if (r.cellReady) cell(spectral_.cell(), result);
      }
    }
    wf_.clear();
  };
  for (const pipeline::CalibratedSample& s : out.samples) {
    const double rate = static_cast<double>(core::sampleRateHz(s.rate));
    if (rate != wfRate) {
      flushWaveform();
      wfRate = rate;
    }
    if (rate != fs && config_.wavesEnabled) ++counts_.samplesOtherRate;
    wf_.push_back({s.time, s.bSr2, s.flags});
    // The dc topic's pick: the first sample at or after each multiple of the cadence.
    if (!haveDc_) {
      nextDc_ = s.time - (s.time % cadenceNs_ + cadenceNs_) % cadenceNs_;
      haveDc_ = true;
    }
    if (config_.xcalEnabled && s.time >= nextDc_) {
      nextDc_ += cadenceNs_ * ((s.time - nextDc_) / cadenceNs_ + 1);
      if (std::isfinite(s.dcSr2.x()))
        dc_.push_back({s.time, s.dcSr2.x(), s.dcSr2.y(), s.spinPeriodS, s.flags});
    }
  }
  flushWaveform();
  (void)p;
  if (config_.xcalEnabled) takeXcal(xcal_.process(dc_, dcOut_).written, result);
}

void MonitorStage::flush(MonitorStageOutput& result) {
  if (config_.noiseEnabled) {
    if (haveSample_) noiseAccumulator_.endSegment(lastSampleTime_, spectraDone_);
    noiseSpectra(result);
    if (noiseNbr_.flush().intervalReady) takeNoise(noiseNbr_, core::BitRate::kNbr, result);
    if (noiseHbr_.flush().intervalReady) takeNoise(noiseHbr_, core::BitRate::kHbr, result);
  }
  if (!config_.xcalEnabled) return;
  for (;;) {
    const auto r = xcal_.flush(dcOut_);
    takeXcal(r.written, result);
    if (r.pending == 0 || r.written == 0) break;
  }
}

void MonitorStage::seek(MonitorStageOutput& result) {
  ++counts_.seeks;
  flush(result);  // the pending estimates with the FGM before the jump, the open intervals closed
  if (config_.xcalEnabled) xcal_.seek();
  spectral_.reset();
  b0Head_ = b0Size_ = 0;
  attitude_.reset();
  haveDc_ = false;
  // The noise intervals: flush() judged the open ones, so one of an earlier time may open next
  // (the baselines stay: the instrument is the same); the spectra ended with the segment.
  lastSpinPeriodS_ = std::numeric_limits<double>::quiet_NaN();
  haveSample_ = false;
}

}  // namespace staff::monitors
