// The streaming forward model of `staff sim`.
#include "simulation/StreamSimulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "calibration/InstrumentModel.hpp"
#include "core/Error.hpp"
#include "simulation/RandomStream.hpp"

namespace staff::simulation {
namespace {

core::Tt2000Ns onCucTick(core::Tt2000Ns t) {
  const auto cuc = core::tt2000ToCuc(t);
  STAFF_ASSERT(cuc.has_value(), "time inside the CUC range (validated scenario)");
  return core::cucToTt2000(*cuc);
}

core::Tt2000Ns secondsToNs(double s) {
  return static_cast<core::Tt2000Ns>(std::llround(s * 1e9));
}

int nextPowerOfTwo(int n) {
  int p = 1;
  while (p < n) p *= 2;
  return p;
}

// How far back pulses are kept behind the block being computed and the packets emitted: more
// than the history of any segment's first block (kTailTimeConstants of the 0.3 Hz high-pass is
// 16 s), so that a new segment can look back across the switch.
constexpr core::Tt2000Ns kPulseKeepNs = 60 * core::kNsPerSecond;

}  // namespace

StreamSimulator::StreamSimulator(const ScenarioSpec& spec, const StreamGeometry& geometry)
    : spec_((spec.validate(), spec)),
      geometry_(geometry),
      chain_(geometry.chain),
      srsToScs_((chain_.dssToSrs().matrix() * chain_.scsToDss().matrix()).inverse()),
      start_(onCucTick(spec.start)),
      end_(start_ + secondsToNs(spec.durationS)),
      field_(spec,
             [&] {
               double maxRate = static_cast<double>(core::sampleRateHz(spec.rate) *
                                                    spec.instrument.oversamplingAt(spec.rate));
               for (const RateChange& c : spec.rateChanges)
                 maxRate =
                     std::max(maxRate, static_cast<double>(core::sampleRateHz(c.rate) *
                                                           spec.instrument.oversamplingAt(c.rate)));
               return 0.45 * maxRate;
             }()),
      pulses_(spec.spin, start_, spec.seed, chain_.phi0Rad()),
      assembler_(spec.telemetry, spec.spacecraft, geometry.apids, spec.seed),
      noiseKey_(RandomStream::mix(spec.seed ^ RandomStream::hash("sensor_noise"))) {
  // Rate segments, each starting on a CUC tick.
  std::vector<std::pair<core::Tt2000Ns, core::BitRate>> starts{{start_, spec.rate}};
  for (const RateChange& c : spec.rateChanges)
    starts.emplace_back(onCucTick(start_ + secondsToNs(c.atS)), c.rate);
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const core::Tt2000Ns segEnd = i + 1 < starts.size() ? starts[i + 1].first : end_;
    Segment s;
    s.rate = starts[i].second;
    s.start = starts[i].first;
    const std::int64_t fs = core::sampleRateHz(s.rate);
    s.samples = ((segEnd - s.start) * fs + core::kNsPerSecond - 1) / core::kNsPerSecond;
    totalSamples_ += static_cast<std::uint64_t>(s.samples);
    segments_.push_back(s);
  }
  // Attitudes: the one at the start (also in force over the first block's look-back, before the
  // start, in the simulator's own history) and the changes.
  attitudes_.push_back({start_, spec.attitude.raDeg, spec.attitude.decDeg});
  for (const AttitudeChange& c : spec.attitude.changes)
    attitudes_.push_back({onCucTick(start_ + secondsToNs(c.atS)), c.raDeg, c.decDeg});
  for (std::size_t i = 0; i < attitudes_.size(); ++i) {
    const AttitudeEvent& a = attitudes_[i];
    attitude_.add(i == 0 ? a.time - 86400 * core::kNsPerSecond : a.time, a.raDeg, a.decDeg);
    if (!attitude_.sr2ToGse(a.time)) {
      const std::string field =
          i == 0 ? "attitude.dec_deg" : "attitude.changes[" + std::to_string(i - 1) + "].dec_deg";
      throw core::ConfigError(
          field, "puts the spin axis within 0.06 deg of the Earth-Sun line: SR2 X is undefined",
          "choose a spin axis away from the Sun direction (Cluster: dec about -60 deg)");
    }
  }
  nextAttitudeTime_ = start_;
  if (spec.fgm.enabled) {
    if (!geometry.apids.apidFor(static_cast<std::uint8_t>(spec.spacecraft),
                                telemetry::PacketKind::kFgm))
      throw core::ConfigError(
          "fgm",
          "no FGM APID for spacecraft " + std::to_string(spec.spacecraft) + " in the APID map",
          "map the FGM kind (ICD 10) in the daemon configuration's apid_map, or leave fgm out");
    const core::Tt2000Ns period = static_cast<core::Tt2000Ns>(spec.fgm.periodUs) * 1000;
    fgmVectors_ = (end_ - start_ + period - 1) / period;
    fgmNoiseKey_ = RandomStream::mix(spec.seed ^ RandomStream::hash("fgm_noise"));
    fgmBuf_.reserve(static_cast<std::size_t>(spec.fgm.vectorsPerPacketValue()));
  }
}

StreamSimulator::~StreamSimulator() = default;

double StreamSimulator::fraction() const {
  return totalSamples_ ? static_cast<double>(counters_.samples) / static_cast<double>(totalSamples_)
                       : 1.0;
}

std::size_t StreamSimulator::retainedItems() const {
  return pulses_.pulses().size() + pending_.size();
}

void StreamSimulator::openSegment() {
  const Segment& seg = segments_[segmentIndex_];
  const std::int64_t fs = core::sampleRateHz(seg.rate);
  oversampling_ = spec_.instrument.oversamplingAt(seg.rate);
  const std::int64_t rate = fs * oversampling_;
  clock_ = core::SampleClock(seg.start, fs);
  overClock_ = core::SampleClock(seg.start, rate);
  std::array<calibration::InstrumentModelParams, 3> model;
  int history = 8;
  for (int c = 0; c < 3; ++c) {
    model[c] = calibration::InstrumentModelParams::unit(seg.rate, spec_.spacecraft, c);
    if (spec_.instrument.transfer == TransferMode::kModel)
      history = std::max(history, ResponseFilter::historyFor(model[c], static_cast<double>(rate),
                                                             kTailTimeConstants));
  }
  int lookahead = 16 * oversampling_;
  const int length = nextPowerOfTwo(std::max(8192, 4 * (history + lookahead)));
  const int valid = (length - history - lookahead) / oversampling_ * oversampling_;
  lookahead = length - history - valid;
  STAFF_ASSERT(static_cast<double>(history + lookahead) / static_cast<double>(rate) * 1e9 <
                   static_cast<double>(kPulseKeepNs),
               "block overlap shorter than the sun pulses kept");
  ResponseFilter::Response response;
  if (spec_.instrument.transfer == TransferMode::kModel)
    response = [model](int c, double f) { return calibration::instrumentResponse(model[c], f); };
  else
    response = [](int, double) { return std::complex<double>(1.0, 0.0); };
  ResponseFilter::NoiseDensity noise;
  if (spec_.sensorNoise.scale > 0.0) {
    const SensorNoiseSpec n = spec_.sensorNoise;
    noise = [n](int, double f) { return n.amplitudeDensity(f); };
  }
  filter_ = std::make_unique<ResponseFilter>(static_cast<double>(rate), history, lookahead, length,
                                             response, noise);
  for (int c = 0; c < 3; ++c) {
    in_[c].assign(static_cast<std::size_t>(length), 0.0);
    white_[c].assign(filter_->hasNoise() ? static_cast<std::size_t>(length) : 0, 0.0);
    out_[c].assign(static_cast<std::size_t>(valid), 0.0);
  }
  gse_.assign(static_cast<std::size_t>(length), Eigen::Vector3d::Zero());
  phi_.assign(static_cast<std::size_t>(length), 0.0);
  nextSample_ = 0;
  pulseCursor_ = 0;
  assembler_.beginSegment(seg.rate, clock_);
  segmentOpen_ = true;
  ++counters_.segments;
}

bool StreamSimulator::next(SimBatch& out) {
  if (finished_) return false;
  if (segmentIndex_ == segments_.size()) {
    pulses_.ensureThrough(end_);
    // Everything still due: FGM vectors too, whatever their CUC rounding.
    emitDue(std::numeric_limits<core::Tt2000Ns>::max(), out);
    finished_ = true;
    return true;
  }
  if (!segmentOpen_) openSegment();
  runBlock(out);
  return true;
}

void StreamSimulator::runBlock(SimBatch& out) {
  const Segment& seg = segments_[segmentIndex_];
  const int m = oversampling_;
  const int length = filter_->fftLength(), history = filter_->history(),
            valid = filter_->validPerBlock();
  const std::int64_t kStart = nextSample_;
  const std::int64_t kCount = std::min<std::int64_t>(valid / m, seg.samples - kStart);
  const std::int64_t jFrom = kStart * m - history;
  pulses_.ensureThrough(overClock_.timeNs(jFrom + length));

  // 1. The field in GSE at the oversampled instants.
  const double band = 0.45 * static_cast<double>(overClock_.rateHz());
  for (int i = 0; i < length; ++i) {
    const double t = overClock_.secondsFrom(start_, jFrom + i);
    gse_[i] = field_.dcGse(t) + field_.wavesGse(t, band);
  }
  field_.addTurbulence(overClock_.secondsFrom(start_, jFrom),
                       1.0 / static_cast<double>(overClock_.rateHz()), band, gse_);
  // 2-3. GSE -> SR2 -> SCS.
  const bool noise = filter_->hasNoise();
  for (int i = 0; i < length; ++i) {
    const std::int64_t j = jFrom + i;
    const auto toGse = attitude_.sr2ToGse(overClock_.timeNs(j));
    STAFF_ASSERT(toGse.has_value(), "attitude known over the whole scenario");
    const Eigen::Vector3d sr2 = toGse->matrix().transpose() * gse_[i];
    const double phi = pulses_.phaseAt(overClock_, j, pulseCursor_);
    phi_[i] = phi;
    const double c = std::cos(phi), s = std::sin(phi);
    const Eigen::Vector3d srs(c * sr2.x() + s * sr2.y(), -s * sr2.x() + c * sr2.y(),
                              sr2.z());  // Rz(-phi)
    const Eigen::Vector3d scs = srsToScs_ * srs;
    for (int a = 0; a < 3; ++a) {
      in_[a][i] = scs(a);
      if (noise) {
        const std::uint64_t key =
            RandomStream::mix(noiseKey_ + 3 * segmentIndex_ + static_cast<std::uint64_t>(a));
        white_[a][i] = RandomStream::normalAt(key, static_cast<std::uint64_t>(j));
      }
    }
  }
  // 4. The instrument's response.
  for (int a = 0; a < 3; ++a) filter_->apply(a, in_[a], white_[a], out_[a]);
  // 5. ADC samples, truth, packets.
  std::vector<SimPacket> made;
  sampleBlock(out, seg, kStart, kCount, history, made);
  nextSample_ += kCount;
  ++counters_.blocks;
  if (nextSample_ == seg.samples) {
    if (assembler_.endSegment(made)) finishPacket(out, made);
    segmentOpen_ = false;
    ++segmentIndex_;
  }
  // Keep the pulses the next block (or the next segment's look-back) and the emission still need.
  const core::Tt2000Ns keepFrom =
      std::min(overClock_.timeNs(jFrom + valid), lastEmit_) - kPulseKeepNs;
  const std::size_t released = pulses_.releaseBefore(keepFrom);
  pulseCursor_ -= std::min(pulseCursor_, released);
}

// Step 5 of runBlock: the kCount output samples of the block (every oversampling-th filtered
// sample after the history) as ADC counts and truth, assembled into packets.
void StreamSimulator::sampleBlock(SimBatch& out, const Segment& seg, std::int64_t kStart,
                                  std::int64_t kCount, int history, std::vector<SimPacket>& made) {
  const int m = oversampling_;
  for (std::int64_t q = 0; q < kCount; ++q) {
    const std::int64_t k = kStart + q;
    const std::size_t i = static_cast<std::size_t>(history + q * m);
    TruthSample t;
    t.time = clock_.timeNs(k);
    t.rate = seg.rate;
    t.segment = static_cast<std::uint32_t>(segmentIndex_ + 1);
    const Eigen::Vector3d dc = field_.dcGse(clock_.secondsFrom(start_, k));
    const Eigen::Matrix3d toSr2 = attitude_.sr2ToGse(t.time)->matrix().transpose();
    t.bGse = core::Vec3<core::frame::Gse>(gse_[i]);
    t.dcGse = core::Vec3<core::frame::Gse>(dc);
    t.bSr2 = core::Vec3<core::frame::Sr2>(toSr2 * gse_[i]);
    t.dcSr2 = core::Vec3<core::frame::Sr2>(toSr2 * dc);
    t.spinPhaseRad = phi_[i];
    static constexpr std::array<core::QualityFlags, 3> kClip{
        core::kAdcSaturatedX, core::kAdcSaturatedY, core::kAdcSaturatedZ};
    for (int a = 0; a < 3; ++a) {
      t.voltsScs[a] = out_[a][static_cast<std::size_t>(q * m)];
      bool clipped = false;
      t.counts[a] = adcCounts(t.voltsScs[a], clipped);
      if (clipped) t.clipped |= kClip[a];
    }
    if (t.clipped) ++counters_.clippedSamples;
    pending_.push_back(t);
    ++counters_.samples;
    if (assembler_.add(t.counts, made)) finishPacket(out, made);
  }
}

void StreamSimulator::finishPacket(SimBatch& out, std::vector<SimPacket>& made) {
  STAFF_ASSERT(made.size() == 1, "one science packet at a time");
  SimPacket p = std::move(made.back());
  made.clear();
  emitDue(p.emitTime, out);
  const auto& flags = assembler_.packetFlags();
  STAFF_ASSERT(flags.size() <= pending_.size(), "truth for every sample of the packet");
  for (std::size_t k = 0; k < flags.size(); ++k) {
    pending_[k].flags = flags[k];
    pending_[k].sent = !p.lost;
    if (flags[k] & core::kSlewLimited) ++counters_.slewLimitedSamples;
    out.truth.push_back(pending_[k]);
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(flags.size()));
  ++counters_.sciencePackets;
  if (p.lost) {
    ++counters_.sciencePacketsLost;
    counters_.samplesLost += flags.size();
  }
  lastEmit_ = std::max(lastEmit_, p.emitTime);
  out.packets.push_back(std::move(p));
}

std::optional<core::Tt2000Ns> StreamSimulator::nextAttitudeAfter(core::Tt2000Ns t) const {
  const core::Tt2000Ns interval = secondsToNs(spec_.attitude.packetIntervalS);
  const std::int64_t i = (t - start_) / interval + 1;
  core::Tt2000Ns next = onCucTick(start_ + i * interval);
  for (const AttitudeEvent& a : attitudes_)
    if (a.time > t) {
      next = std::min(next, a.time);
      break;
    }
  if (next >= end_) return std::nullopt;
  return next;
}

StreamSimulator::FgmPacketPlan StreamSimulator::fgmPlan() const {
  const std::int64_t perPacket = spec_.fgm.vectorsPerPacketValue();
  const core::Tt2000Ns period = static_cast<core::Tt2000Ns>(spec_.fgm.periodUs) * 1000;
  FgmPacketPlan p;
  p.firstIndex = nextFgm_ * perPacket;
  p.n = static_cast<int>(std::min<std::int64_t>(perPacket, fgmVectors_ - p.firstIndex));
  p.first = onCucTick(start_ + p.firstIndex * period);
  p.emit = p.first + (p.n - 1) * period;
  return p;
}

SimPacket StreamSimulator::makeFgm(const FgmPacketPlan& plan) {
  const FgmSpec& f = spec_.fgm;
  const double band = 0.45e6 / static_cast<double>(f.periodUs);
  const bool oneTime =
      f.timingErrorS.x() == f.timingErrorS.y() && f.timingErrorS.y() == f.timingErrorS.z();
  const double c = std::cos(f.spinPhaseErrorDeg * std::numbers::pi / 180.0),
               s = std::sin(f.spinPhaseErrorDeg * std::numbers::pi / 180.0);
  Eigen::Matrix3d rz;
  rz << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  auto field = [&](double tS) {
    Eigen::Vector3d b =
        field_.dcGse(tS) + field_.wavesGse(tS, band) + field_.turbulenceGse(tS, band);
    if (f.spinPhaseErrorDeg != 0.0) {
      const Eigen::Matrix3d r = attitude_.sr2ToGse(start_ + secondsToNs(tS))->matrix();
      b = r * rz * r.transpose() * b;
    }
    return b;
  };
  fgmBuf_.clear();
  for (int i = 0; i < plan.n; ++i) {
    const core::Tt2000Ns t = plan.first + static_cast<core::Tt2000Ns>(i) * f.periodUs * 1000;
    const double tS = static_cast<double>(t - start_) * 1e-9;
    const std::int64_t k = plan.firstIndex + i;
    std::array<float, 3> v{};
    const Eigen::Vector3d same = oneTime ? field(tS + f.timingErrorS.x()) : Eigen::Vector3d::Zero();
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d b = oneTime ? same : field(tS + f.timingErrorS(a));
      double x = (1.0 + f.gainError(a)) * b(a) + f.offsetNt(a);
      if (f.noiseRmsNt(a) > 0.0)
        x += f.noiseRmsNt(a) * RandomStream::normalAt(fgmNoiseKey_ + static_cast<std::uint64_t>(a),
                                                      static_cast<std::uint64_t>(k));
      v[static_cast<std::size_t>(a)] = static_cast<float>(x);
    }
    fgmBuf_.push_back(v);
  }
  ++nextFgm_;
  ++counters_.fgmPackets;
  counters_.fgmVectors += static_cast<std::uint64_t>(plan.n);
  return assembler_.fgm(plan.first, f.periodUs, fgmBuf_);
}

void StreamSimulator::emitDue(core::Tt2000Ns upTo, SimBatch& out) {
  for (;;) {
    if (nextFgm_ * spec_.fgm.vectorsPerPacketValue() < fgmVectors_) {
      // FGM packets go first when they are due before the next pulse and attitude (same time:
      // first).
      const FgmPacketPlan plan = fgmPlan();
      const auto& stored = pulses_.pulses();
      const std::int64_t idx = stored.empty() ? -1 : nextPulse_ - stored.front().number;
      const bool pulseEarlier = idx >= 0 && idx < static_cast<std::int64_t>(stored.size()) &&
                                stored[static_cast<std::size_t>(idx)].time < plan.emit &&
                                stored[static_cast<std::size_t>(idx)].time <= upTo &&
                                stored[static_cast<std::size_t>(idx)].time < end_;
      const bool attitudeEarlier =
          haveAttitude_ && nextAttitudeTime_ < plan.emit && nextAttitudeTime_ <= upTo;
      if (plan.emit <= upTo && !pulseEarlier && !attitudeEarlier) {
        SimPacket p = makeFgm(plan);
        lastEmit_ = std::max(lastEmit_, p.emitTime);
        out.packets.push_back(std::move(p));
        continue;
      }
    }
    const SunPulse* pulse = nullptr;
    const auto& stored = pulses_.pulses();
    if (!stored.empty()) {
      const std::int64_t idx = nextPulse_ - stored.front().number;
      STAFF_ASSERT(idx >= 0, "a pulse released before it was emitted");
      if (idx < static_cast<std::int64_t>(stored.size()))
        pulse = &stored[static_cast<std::size_t>(idx)];
    }
    const bool pulseDue = pulse && pulse->time <= upTo && pulse->time < end_;
    const bool attitudeDue = haveAttitude_ && nextAttitudeTime_ <= upTo;
    if (!pulseDue && !attitudeDue) break;
    if (attitudeDue && (!pulseDue || nextAttitudeTime_ <= pulse->time)) {
      const AttitudeEvent* now = &attitudes_.front();
      for (const AttitudeEvent& a : attitudes_)
        if (a.time <= nextAttitudeTime_) now = &a;
      SimPacket p = assembler_.attitude(nextAttitudeTime_, now->raDeg, now->decDeg);
      ++counters_.attitudePackets;
      if (p.lost) ++counters_.attitudePacketsLost;
      lastEmit_ = std::max(lastEmit_, p.emitTime);
      out.packets.push_back(std::move(p));
      const auto next = nextAttitudeAfter(nextAttitudeTime_);
      haveAttitude_ = next.has_value();
      if (next) nextAttitudeTime_ = *next;
    } else {
      SimPacket p = assembler_.sunPulse(pulse->time, pulse->periodUs, !pulse->sent);
      ++counters_.sunPulses;
      if (p.lost) ++counters_.sunPulsesDropped;
      lastEmit_ = std::max(lastEmit_, p.emitTime);
      out.packets.push_back(std::move(p));
      ++nextPulse_;
    }
  }
}

}  // namespace staff::simulation
