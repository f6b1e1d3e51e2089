// One spacecraft's calibration pipeline.
#include "pipeline/SpacecraftPipeline.hpp"

#include <cmath>

#include "core/Error.hpp"
#include "telemetry/Packets.hpp"

namespace staff::pipeline {
namespace {

// The longest run of samples whose SR2 -> GSE is interpolated (sr2ToGseAt).
constexpr core::Tt2000Ns kGseRunNs = 60 * core::kNsPerSecond;

}  // namespace

const char* eventKindName(EventKind k) {
  switch (k) {
    case EventKind::kSegmentStart:
      return "segment_start";
    case EventKind::kSegmentEnd:
      return "segment_end";
    case EventKind::kModeChange:
      return "mode_change";
    case EventKind::kAttitudeUpdate:
      return "attitude_update";
    case EventKind::kSunPulseRejected:
      return "sun_pulse_rejected";
    case EventKind::kSpinModelStart:
      return "spin_model_start";
  }
  return "unknown";
}

void SpacecraftPipeline::stampPosition(PipelineEvent& e) const {
  // Events not tied to a sample: where the stream stood (the next sample's index, the current
  // segment and rate), so that subscribers can place them.
  e.firstSampleIndex = samplesIn_;
  e.segment = segment_;
  e.rate = rate_.value_or(core::BitRate::kNbr);
  e.previousRate = e.rate;
}

void PipelineConfig::validate() const {
  if (spacecraft < 1 || spacecraft > 4)
    throw core::ConfigError("spacecraft.id", "must be 1..4", "give the spacecraft number");
  chain.validate();
  spin.validate();
  attitude.validate();
  deconvolver.validate();
  if (gseHighPassHz < 0.0 ||
      gseHighPassHz >= 0.25 * static_cast<double>(core::sampleRateHz(core::BitRate::kNbr)))
    throw core::ConfigError("calibration.gse_high_pass_hz",
                            "must be 0 (off) or in (0, fs/4 of NBR = 6.25 Hz)",
                            "use 0.6 (paper 5.7) or 0");
}

namespace {

const char* verdictName(frames::PulseVerdict v) {
  switch (v) {
    case frames::PulseVerdict::kAccepted:
      return "accepted";
    case frames::PulseVerdict::kFlagged:
      return "disagrees_with_model";
    case frames::PulseVerdict::kNewSegment:
      return "new_spin_segment";
    case frames::PulseVerdict::kOutOfOrder:
      return "out_of_order";
    case frames::PulseVerdict::kInvalid:
      return "invalid_period";
  }
  return "unknown";
}

}  // namespace

SpacecraftPipeline::SpacecraftPipeline(const PipelineConfig& config, RateCalibrations calibrations)
    : config_(config),
      calibrations_(std::move(calibrations)),
      chain_(config.chain),
      spin_(config.spin, chain_.phi0Rad()),
      attitude_(config.attitude) {
  config_.validate();
  STAFF_ASSERT(calibrations_.nbr && calibrations_.hbr, "calibrations for both rates");
}

calibration::StreamingDeconvolver& SpacecraftPipeline::deconvolver(core::BitRate r) {
  auto& d = r == core::BitRate::kNbr ? nbr_ : hbr_;
  if (!d) {
    d = std::make_unique<calibration::StreamingDeconvolver>(calibrations_.get(r),
                                                            config_.deconvolver);
  }
  return *d;
}

void SpacecraftPipeline::setCalibrations(RateCalibrations next) {
  STAFF_ASSERT(next.nbr && next.hbr, "calibrations for both rates");
  nextCalibrations_ = std::move(next);
}

void SpacecraftPipeline::prepare() {
  deconvolver(core::BitRate::kNbr);
  deconvolver(core::BitRate::kHbr);
}

void SpacecraftPipeline::push(const telemetry::FrontEndItem& item, PipelineOutput& out) {
  if (const auto* t = std::get_if<telemetry::TrackedScience>(&item)) {
    onScience(*t, out);
  } else if (const auto* p = std::get_if<telemetry::SunPulsePacket>(&item)) {
    addSunPulse(p->time, static_cast<double>(p->spinPeriodUs) * 1e-6, out);
  } else if (const auto* a = std::get_if<telemetry::AttitudePacket>(&item)) {
    attitude_.add(a->time, a->raDeg, a->decDeg);
    PipelineEvent e;
    e.kind = EventKind::kAttitudeUpdate;
    e.time = a->time;
    stampPosition(e);
    e.raDeg = a->raDeg;
    e.decDeg = a->decDeg;
    out.events.push_back(e);
  }
}

void SpacecraftPipeline::addSunPulse(core::Tt2000Ns t, double periodS, PipelineOutput& out) {
  const auto verdict = spin_.addPulse(t, periodS);
  if (verdict == frames::PulseVerdict::kAccepted && !spinModelStarted_) {
    spinModelStarted_ = true;
    PipelineEvent e;
    e.kind = EventKind::kSpinModelStart;
    e.time = t;
    stampPosition(e);
    out.events.push_back(e);
  } else if (verdict != frames::PulseVerdict::kAccepted) {
    PipelineEvent e;
    e.kind = EventKind::kSunPulseRejected;
    e.time = t;
    stampPosition(e);
    e.reason = verdictName(verdict);
    out.events.push_back(e);
  }
}

void SpacecraftPipeline::endSegment(PipelineOutput& out) {
  if (!rate_ || !segmentOpen_) return;
  segmentOpen_ = false;
  fixFrameStates(static_cast<std::int64_t>(segmentSamples_));
  cal_.clear();
  deconvolver(*rate_).flush(deconvolverOutput(out));
  emit(cal_, out);
  drainHighPass(out);
  PipelineEvent e;
  e.kind = EventKind::kSegmentEnd;
  e.segment = segment_;
  e.rate = *rate_;
  e.samples = segmentSamples_;
  e.firstSampleIndex = segmentFirstIndex_;
  e.time = spans_.empty() ? 0 : spans_.back().clock.timeNs(spans_.back().n - 1);
  out.events.push_back(e);
  STAFF_ASSERT(samplesOut_ == samplesIn_, "a flushed segment leaves no sample behind");
  STAFF_ASSERT(frameHead_ == frameStates_.size(), "every fixed frame state was used");
  frameStates_.clear();
  frameHead_ = 0;
  spans_.clear();
  frameBase_ = 0;
  fixedEnd_ = 0;
}

void SpacecraftPipeline::beginSegment(core::BitRate rate, std::uint32_t segment,
                                      const std::optional<telemetry::SegmentStart>& start,
                                      core::Tt2000Ns time, PipelineOutput& out) {
  const std::optional<core::BitRate> previous = rate_;
  endSegment(out);
  if (nextCalibrations_) {
    calibrations_ = std::move(*nextCalibrations_);
    nextCalibrations_.reset();
    nbr_.reset();  // rebuilt for the new calibrations on first use
    hbr_.reset();
  }
  rate_ = rate;
  segmentOpen_ = true;
  segment_ = segment;
  segmentFirstIndex_ = samplesIn_;
  segmentSamples_ = 0;
  if (config_.gseHighPassHz > 0.0) {
    auto& f = rate == core::BitRate::kNbr ? highPassNbr_ : highPassHbr_;
    if (!f)
      f = std::make_unique<LinearPhaseHighPass>(config_.gseHighPassHz,
                                                static_cast<double>(core::sampleRateHz(rate)));
    highPass_ = f.get();
    highPass_->reset();
    highPassPushed_ = 0;
  }
  PipelineEvent e;
  e.kind = EventKind::kSegmentStart;
  e.time = time;
  e.segment = segment;
  e.rate = rate;
  e.previousRate = previous.value_or(rate);
  e.start = start;
  e.firstSampleIndex = samplesIn_;
  e.reason = start ? telemetry::segmentStartReasonName(start->reason) : "volts_segment";
  out.events.push_back(e);
  if (previous && *previous != rate) {
    PipelineEvent m = e;
    m.kind = EventKind::kModeChange;
    out.events.push_back(m);
  }
}

void SpacecraftPipeline::onScience(const telemetry::TrackedScience& t, PipelineOutput& out) {
  const telemetry::SciencePacket& p = t.packet;
  if (t.start) beginSegment(p.rate, t.segment, t.start, p.t0, out);
  if (t.start && t.start->timeStep) {
    // The on-board clock stepped (confirmed, ICD 8 v1.2): the pulses it timed before no longer
    // give the phase of samples it times now. The old segment is out (beginSegment flushed it);
    // the model starts again at the next pulse, and a new SPIN_MODEL_START says so.
    spin_.forgetPulses();
    spinModelStarted_ = false;
  }
  STAFF_ASSERT(rate_ && *rate_ == p.rate && segmentOpen_,
               "a science packet inside an open segment of its rate");
  in_.resize(p.n);
  for (int k = 0; k < p.n; ++k) {
    for (int c = 0; c < 3; ++c) in_[k].volts[c] = telemetry::countsToVolts(p.counts[c][k]);
    in_[k].flags = p.flags[k];
  }
  ingest(core::SampleClock(p.t0, core::sampleRateHz(p.rate)), t.firstIndexInSegment, out);
}

void SpacecraftPipeline::pushVolts(core::BitRate key, bool startSegment,
                                   const core::SampleClock& clock,
                                   std::span<const std::array<double, 3>> volts,
                                   std::span<const core::QualityFlags> flags, PipelineOutput& out) {
  STAFF_ASSERT(volts.size() == flags.size(), "a flag per sample");
  STAFF_ASSERT(static_cast<double>(clock.rateHz()) == calibrations_.get(key)->sampleRateHz(),
               "the clock runs at the calibration's sample rate");
  if (startSegment || !rate_ || *rate_ != key || !segmentOpen_)
    beginSegment(key, segment_ + 1, std::nullopt, clock.t0(), out);
  const std::int64_t first = static_cast<std::int64_t>(segmentSamples_);
  in_.resize(volts.size());
  for (std::size_t k = 0; k < volts.size(); ++k) {
    in_[k].volts = volts[k];
    in_[k].flags = flags[k];
  }
  ingest(clock, first, out);
}

void SpacecraftPipeline::ingest(const core::SampleClock& clock, std::int64_t firstIndexInSegment,
                                PipelineOutput& out) {
  const int n = static_cast<int>(in_.size());
  spans_.push_back(Span{firstIndexInSegment, n, clock, samplesIn_});
  phases_.resize(in_.size());
  spin_.evaluate(clock, 0, phases_);
  for (int k = 0; k < n; ++k) {
    calibration::CalInputSample& s = in_[k];
    // The fit phase: the spin model as known now (any constant offset is absorbed by the fit).
    const frames::SpinPhase& ph = phases_[k];
    s.fitPhaseRad = (ph.flags & core::kNoSpinModel) ? calibration::kUnknown : ph.phiRad;
    s.spinPeriodS = (ph.flags & core::kNoSpinModel) ? calibration::kUnknown : ph.periodS;
  }
  samplesIn_ += static_cast<std::uint64_t>(n);
  segmentSamples_ += static_cast<std::uint64_t>(n);
  calibration::StreamingDeconvolver& d = deconvolver(*rate_);
  if (d.samplesInSegment() == 0) {
    // The segment's first sample as a number since J2000 (the tone tracking's update grid: a run
    // started elsewhere in the same stream, a day file, updates at the same samples).
    const auto fs = static_cast<double>(clock.rateHz());
    const auto t0 = static_cast<double>(clock.t0()) * 1e-9;
    d.setFirstSampleNumber(std::llround(t0 * fs) - firstIndexInSegment);
  }
  fixFrameStates(d.completeSamples(d.samplesInSegment() + n));
  cal_.clear();
  d.process(in_, deconvolverOutput(out));
  emit(cal_, out);
}

void SpacecraftPipeline::fixFrameStates(std::int64_t segmentEnd) {
  // spans_ holds every packet with a sample not yet output, so every sample to fix.
  for (const Span& sp : spans_) {
    const std::int64_t from = std::max(fixedEnd_, sp.segmentIndex0);
    const std::int64_t to = std::min(segmentEnd, sp.segmentIndex0 + sp.n);
    if (from < to) {
      // Per run of samples: the spin phase of the whole run in one call, the attitude looked up
      // again only when the next one comes into force (the same values as per sample).
      phases_.resize(static_cast<std::size_t>(to - from));
      spin_.evaluate(sp.clock, from - sp.segmentIndex0, phases_);
      core::SampleCursor cur(sp.clock, from - sp.segmentIndex0);
      std::optional<core::Vec3<core::frame::GeiJ2000>> axis;
      core::Tt2000Ns until = 0;
      if (frameHead_ == frameStates_.size()) {
        frameStates_.clear();
        frameHead_ = 0;
        frameBase_ = from;
      } else if (frameHead_ > frameStates_.size() / 2) {  // keep the live part at the front
        frameStates_.erase(frameStates_.begin(),
                           frameStates_.begin() + static_cast<std::ptrdiff_t>(frameHead_));
        frameHead_ = 0;
      }
      for (std::int64_t i = from; i < to; ++i, cur.next()) {
        const core::Tt2000Ns t = cur.timeNs();
        if (i == from || t >= until) axis = attitude_.spinAxisGeiJ2000(t, until);
        frameStates_.push_back(FrameState{phases_[static_cast<std::size_t>(i - from)], axis});
      }
    }
    fixedEnd_ = std::max(fixedEnd_, to);
  }
  STAFF_ASSERT(fixedEnd_ >= segmentEnd, "the samples to fix are in known packets");
}

void SpacecraftPipeline::setOutputChunk(std::size_t chunkSamples,
                                        std::function<void(PipelineOutput&)> sink) {
  STAFF_ASSERT(chunkSamples > 0 && sink, "a chunk size and a sink");
  chunkSamples_ = chunkSamples;
  sink_ = std::move(sink);
}

calibration::DeconvolverOutput SpacecraftPipeline::deconvolverOutput(PipelineOutput& out) {
  if (!sink_) return {cal_};
  // Pieces of a deconvolver block go through emit() (and on to sink_) as they come.
  return {cal_, chunkSamples_, [this, &out](std::vector<calibration::CalOutputSample>& cal) {
            emit(cal, out);
            cal.clear();
          }};
}

bool SpacecraftPipeline::prepareNextBlock() {
  return rate_ && segmentOpen_ && deconvolver(*rate_).prepareNextBlock();
}

void SpacecraftPipeline::setLatency(calibration::DeconvolverLatency latency, PipelineOutput& out) {
  if (config_.deconvolver.latency == latency) return;
  config_.deconvolver.latency = latency;
  for (auto* d : {nbr_.get(), hbr_.get()})
    if (d) d->setLatency(latency);
  if (latency == calibration::DeconvolverLatency::kLow && rate_ && segmentOpen_) {
    cal_.clear();
    deconvolver(*rate_).process({}, deconvolverOutput(out));
    emit(cal_, out);
  }
}

void SpacecraftPipeline::flush(PipelineOutput& out) {
  endSegment(out);
  rate_.reset();
}

void SpacecraftPipeline::closeSegment(PipelineOutput& out) {
  endSegment(out);
}

void SpacecraftPipeline::seek(PipelineOutput& out) {
  endSegment(out);
  // Pulses and attitudes of the old place do not hold at the new one: a sample there before the
  // new place's first pulse or attitude is flagged (no spin model, attitude missing) rather than
  // despun or rotated with a model of another time.
  spin_.forgetPulses();
  spinModelStarted_ = false;
  attitude_.reset();
  gseRun_.valid = false;
}

void SpacecraftPipeline::emit(const std::vector<calibration::CalOutputSample>& cal,
                              PipelineOutput& out) {
  const Eigen::Matrix3d scsToDss = chain_.scsToDss().matrix();
  core::SampleCursor cur;  // the time of consecutive outputs of one packet by integer steps
  const Span* curSpan = nullptr;
  for (const calibration::CalOutputSample& o : cal) {
    while (!spans_.empty() && o.index >= spans_.front().segmentIndex0 + spans_.front().n)
      spans_.pop_front();
    STAFF_ASSERT(!spans_.empty() && o.index >= spans_.front().segmentIndex0,
                 "an output of a known packet");
    const Span& sp = spans_.front();
    const std::int64_t k = o.index - sp.segmentIndex0;
    if (curSpan == &sp && cur.index() + 1 == k) {
      cur.next();
    } else {
      cur = core::SampleCursor(sp.clock, k);
      curSpan = &sp;
    }
    // Made in its place in the output (a copy less), or waiting for the high-pass (toGse).
    CalibratedSample& s =
        highPass_ ? (highPassScratch_ = CalibratedSample{}) : out.samples.emplace_back();
    s.sampleIndex = sp.sampleIndex0 + static_cast<std::uint64_t>(k);
    s.time = cur.timeNs();
    s.rate = *rate_;
    s.segment = segment_;
    s.bScs = core::Vec3<core::frame::Scs>(o.bNt[0], o.bNt[1], o.bNt[2]);
    s.bDss = chain_.scsToDss() * s.bScs;
    s.flags = o.flags;
    // Step 4: despin with the phase fixed when the sample's window completed, Nkern/2 samples after
    // it arrived (fixFrameStates).
    STAFF_ASSERT(frameHead_ < frameStates_.size() && frameBase_ == o.index,
                 "a fixed frame state per output");
    const FrameState fs = frameStates_[frameHead_++];
    ++frameBase_;
    const frames::SpinPhase& ph = fs.phase;
    s.flags |= ph.flags;
    const bool spinKnown = (ph.flags & core::kNoSpinModel) == 0;
    const double nan = kNaN;
    if (spinKnown) {
      s.spinPhaseRad = ph.phiRad;
      s.spinPeriodS = ph.periodS;
      const auto dssToSr2 = chain_.dssToSr2(ph.phiRad);
      s.bSr2 = dssToSr2 * s.bDss;
      // Spin-plane DC field: the spin tone on DSS X and Y, despun (ICD 9, paper 9.3.1).
      if (!std::isnan(o.toneNt[0].real())) {
        const auto dc = o.dcScsNt();
        Eigen::Vector3d dss = core::mul3(scsToDss, Eigen::Vector3d(dc[0], dc[1], dc[2]));
        dss.z() = 0.0;
        const auto sr2 = dssToSr2 * core::Vec3<core::frame::Dss>(dss);
        s.dcSr2 = core::Vec3<core::frame::Sr2>(sr2.x(), sr2.y(), 0.0);
      } else {
        s.dcSr2 = core::Vec3<core::frame::Sr2>(nan, nan, nan);
      }
    } else {
      s.bSr2 = core::Vec3<core::frame::Sr2>(nan, nan, nan);
      s.dcSr2 = core::Vec3<core::frame::Sr2>(nan, nan, nan);
    }
    // Misalignment (paper 5.5, docs/calibration.md): spin-tone amplitudes in DSS. The tone is
    // one per deconvolver window (Nshift outputs): theta is computed again only when it changes.
    if (!std::isnan(o.toneNt[0].real()) && o.toneNt == thetaTone_) {
      s.thetaRad = thetaRad_;
    } else if (!std::isnan(o.toneNt[0].real())) {
      Eigen::Vector3d re, im;
      for (int c = 0; c < 3; ++c) {
        re(c) = o.toneNt[c].real();
        im(c) = o.toneNt[c].imag();
      }
      const Eigen::Vector3d ar = core::mul3(scsToDss, re), ai = core::mul3(scsToDss, im);
      const double ax = std::hypot(ar.x(), ai.x()), ay = std::hypot(ar.y(), ai.y()),
                   az = std::hypot(ar.z(), ai.z());
      const double plane = std::sqrt(0.5 * (ax * ax + ay * ay));
      s.thetaRad = plane > 0.0 ? std::asin(std::min(1.0, az / plane)) : nan;
      thetaTone_ = o.toneNt;
      thetaRad_ = s.thetaRad;
    }
    if (highPass_)
      toGse(std::move(highPassScratch_), fs.axis, out);
    else
      outputInPlace(fs.axis, out);
  }
}

// Step 6: GSE from the attitude (never invented before the first attitude), through the optional
// high-pass (which delays the samples by its own D: they leave in order, each once).
void SpacecraftPipeline::toGse(CalibratedSample&& s,
                               const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis,
                               PipelineOutput& out) {
  if (!highPass_) {
    finishGse(s, s.bSr2.v, axis);
    output(std::move(s), out);
    return;
  }
  const Eigen::Vector3d y = highPass_->push(s.bSr2.v);
  highPassPending_.push_back(std::move(s));
  highPassAxes_.push_back(axis);
  if (++highPassPushed_ > static_cast<std::uint64_t>(highPass_->delay()))
    releaseHighPassed(y, false, out);
}

void SpacecraftPipeline::releaseHighPassed(const Eigen::Vector3d& y, bool rightEdge,
                                           PipelineOutput& out) {
  CalibratedSample c = std::move(highPassPending_.front());
  highPassPending_.pop_front();
  const auto axis = highPassAxes_.front();
  highPassAxes_.pop_front();
  if (rightEdge ||
      c.sampleIndex - segmentFirstIndex_ < static_cast<std::uint64_t>(highPass_->delay()))
    c.flags |= core::kGseHighPassEdge;
  finishGse(c, y, axis);
  output(std::move(c), out);
}

void SpacecraftPipeline::output(CalibratedSample&& s, PipelineOutput& out) {
  out.samples.push_back(std::move(s));
  appended(out);
}

void SpacecraftPipeline::outputInPlace(const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis,
                                       PipelineOutput& out) {
  CalibratedSample& s = out.samples.back();
  finishGse(s, s.bSr2.v, axis);
  appended(out);
}

void SpacecraftPipeline::appended(PipelineOutput& out) {
  ++samplesOut_;
  if (sink_ && out.samples.size() >= chunkSamples_) {
    sink_(out);
    STAFF_ASSERT(out.samples.empty(), "the output sink consumes the samples");
  }
}

void SpacecraftPipeline::drainHighPass(PipelineOutput& out) {
  if (!highPass_) return;
  // The right-hand constant extension: the last value repeated until every sample is out.
  const Eigen::Vector3d last =
      highPassPending_.empty() ? Eigen::Vector3d::Zero() : highPassPending_.back().bSr2.v;
  while (!highPassPending_.empty()) releaseHighPassed(highPass_->push(last), true, out);
}

std::optional<Eigen::Matrix3d> SpacecraftPipeline::sr2ToGseAt(
    core::Tt2000Ns t, const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis) {
  if (!axis) return std::nullopt;
  GseRun& r = gseRun_;
  if (r.valid && t >= r.from && t < r.to && r.axis == axis->v)
    return r.atFrom + static_cast<double>(t - r.from) * r.perNs;
  r.valid = false;
  const core::Tt2000Ns spacing = attitude_.gseNodeSpacingNs();
  if (spacing == 0) {  // exact at every query
    const auto m = attitude_.sr2ToGse(t, axis);
    return m ? std::optional<Eigen::Matrix3d>(m->matrix()) : std::nullopt;
  }
  // SR2 -> GSE turns with GSE, about 1 deg a day: across a run of at most kGseRunNs the straight
  // line between the exact ends departs from it by (2e-7 rad/s x 60 s)^2 / 8 ~ 2e-11 rad
  // (docs/frames.md 2). The runs are a fixed grid that divides the node spacing (the GEI -> GSE
  // interpolation has its kinks at nodes), so that a sample's GSE does not depend on where the
  // processing started (a day file and the whole span agree bit for bit).
  const core::Tt2000Ns step = spacing / ((spacing + kGseRunNs - 1) / kGseRunNs);
  const core::Tt2000Ns from = (t >= 0 ? t / step : -((-t + step - 1) / step)) * step;
  const core::Tt2000Ns to = from + step;
  const auto a = attitude_.sr2ToGse(from, axis);
  const auto b = attitude_.sr2ToGse(to, axis);
  if (!a || !b) {  // near the Earth-Sun line at an end of the run: exact per sample
    const auto m = attitude_.sr2ToGse(t, axis);
    return m ? std::optional<Eigen::Matrix3d>(m->matrix()) : std::nullopt;
  }
  r = GseRun{true, axis->v,     from,
             to,   a->matrix(), (b->matrix() - a->matrix()) / static_cast<double>(to - from)};
  return r.atFrom + static_cast<double>(t - r.from) * r.perNs;
}

bool SpacecraftPipeline::hasSr2ToGseAt(
    core::Tt2000Ns t, const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis) {
  if (!axis) return false;
  const GseRun& r = gseRun_;
  if (r.valid && t >= r.from && t < r.to && r.axis == axis->v) return true;  // as sr2ToGseAt
  return sr2ToGseAt(t, axis).has_value();
}

void SpacecraftPipeline::finishGse(CalibratedSample& s, const Eigen::Vector3d& sr2ForGse,
                                   const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis) {
  const double nan = kNaN;
  if (!config_.gseVectors) {  // the flag alone, without the interpolated matrix per sample
    if (!hasSr2ToGseAt(s.time, axis)) s.flags |= core::kAttitudeMissing;
    s.bGse = core::Vec3<core::frame::Gse>(nan, nan, nan);
    s.dcGse = s.bGse;
    return;
  }
  const auto toGse = sr2ToGseAt(s.time, axis);
  if (!toGse) s.flags |= core::kAttitudeMissing;
  if (toGse && (s.flags & core::kNoSpinModel) == 0 && config_.gseVectors) {
    s.bGse = core::Vec3<core::frame::Gse>(core::mul3(*toGse, sr2ForGse));
    s.dcGse = core::Vec3<core::frame::Gse>(core::mul3(*toGse, s.dcSr2.v));
  } else {
    s.bGse = core::Vec3<core::frame::Gse>(nan, nan, nan);
    s.dcGse = s.bGse;
  }
}

}  // namespace staff::pipeline
