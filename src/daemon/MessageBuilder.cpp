// Protobuf mapping of pipeline outputs.
#include "daemon/MessageBuilder.hpp"

#include <chrono>
#include <cmath>
#include <numbers>

#include "config/Topics.hpp"

namespace staff::transport {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
// A waveform sample costs 3 doubles, a time and a flag word: 24 + 8 + up to 5 octets. 1600 samples
// keep a block below 64 KiB with room for the header.
constexpr int kMaxBlockSamples = 1600;

std::int64_t unixNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

v1::Rate toProto(core::BitRate r) {
  return r == core::BitRate::kNbr ? v1::NBR : v1::HBR;
}

void stampHeader(v1::Header* h, int spacecraft, const HeaderContext& context,
                 std::uint64_t sequence, core::Tt2000Ns firstTime, core::BitRate rate) {
  h->set_schema_version(1);
  h->set_spacecraft(static_cast<std::uint32_t>(spacecraft));
  h->set_rate(toProto(rate));
  h->set_mode(context.mode);
  h->set_run_id(context.runId);
  h->set_sequence(sequence);
  h->set_first_sample_tt2000_ns(firstTime);
  h->set_sample_rate_hz(static_cast<double>(core::sampleRateHz(rate)));
  h->set_calibration_id(rate == core::BitRate::kNbr ? context.calibrationIdNbr
                                                    : context.calibrationIdHbr);
  h->set_published_unix_ns(unixNowNs());
}

struct MessageBuilder::Block {
  std::string topic;
  std::string frameLabel;
  v1::Frame frame = v1::SR2;
  v1::WaveformBlock msg;
  std::uint64_t nextIndex = 0;  // index the next sample must have to continue the block
  core::BitRate rate = core::BitRate::kNbr;
  int capacity = 0;
  bool open = false;
};

MessageBuilder::MessageBuilder(int spacecraft, const OutputSpec& output, HeaderContext context,
                               TopicSequencer& sequencer)
    : sc_(spacecraft),
      output_(output),
      ctx_(std::move(context)),
      sequencer_(&sequencer),
      topicSr2_(spacecraftTopic(spacecraft, "wf.sr2")),
      topicGse_(spacecraftTopic(spacecraft, "wf.gse")),
      topicDc_(spacecraftTopic(spacecraft, "dc.sr2")),
      topicSpectra_(spacecraftTopic(spacecraft, "spectra.sr2")),
      topicEvent_(spacecraftTopic(spacecraft, "event")),
      sr2_(std::make_unique<Block>()),
      gse_(std::make_unique<Block>()),
      dcCadence_(output.dcCadenceS),
      spectra_(pipeline::SpectraConfig{output.spectraIntervalS, output.spectraNfftNbr,
                                       output.spectraNfftHbr,
                                       pipeline::SpectraTiling::kFromSegmentStart}) {
  sr2_->topic = topicSr2_;
  sr2_->frame = v1::SR2;
  sr2_->frameLabel = "sr2";
  gse_->topic = topicGse_;
  gse_->frame = v1::GSE;
  gse_->frameLabel = "gse";
}

MessageBuilder::~MessageBuilder() = default;

void MessageBuilder::header(v1::Header* h, const std::string& topic, std::uint64_t firstIndex,
                            core::Tt2000Ns firstTime, core::BitRate rate) {
  lastSequence_ = sequencer_->next(topic);
  stampHeader(h, sc_, ctx_, lastSequence_, firstTime, rate);
  h->set_first_sample_index(firstIndex);
}

void MessageBuilder::closeBlock(Block& b, std::vector<OutgoingMessage>& out) {
  if (!b.open) return;
  const auto n = static_cast<std::uint64_t>(b.msg.bx_nt_size());
  header(b.msg.mutable_header(), b.topic, b.nextIndex - n, b.msg.tt2000_ns(0), b.rate);
  OutgoingMessage m;
  m.topic = b.topic;
  m.samples = n;
  m.frame = b.frameLabel;
  m.sequence = lastSequence_;
  b.msg.SerializeToString(&m.payload);
  out.push_back(std::move(m));
  b.msg.Clear();
  b.open = false;
}

void MessageBuilder::addSample(Block& b, const pipeline::CalibratedSample& s,
                               const Eigen::Vector3d& v, std::vector<OutgoingMessage>& out) {
  if (b.open && (s.sampleIndex != b.nextIndex || s.rate != b.rate ||
                 b.msg.bx_nt_size() >= b.capacity || s.segment != b.msg.segment()))
    closeBlock(b, out);
  if (!b.open) {
    b.open = true;
    b.rate = s.rate;
    b.msg.set_frame(b.frame);
    b.msg.set_dc_included(false);
    b.msg.set_segment(s.segment);
    const double fs = static_cast<double>(core::sampleRateHz(s.rate));
    b.capacity =
        std::clamp(static_cast<int>(std::lround(output_.blockSeconds * fs)), 1, kMaxBlockSamples);
  }
  b.msg.add_tt2000_ns(s.time);
  b.msg.add_bx_nt(v.x());
  b.msg.add_by_nt(v.y());
  b.msg.add_bz_nt(v.z());
  b.msg.add_quality(s.flags);
  b.nextIndex = s.sampleIndex + 1;
}

void MessageBuilder::spectra(const pipeline::SpectrumResult& r, std::vector<OutgoingMessage>& out) {
  v1::Spectrum msg;
  header(msg.mutable_header(), topicSpectra_, 0, r.start, r.rate);
  msg.set_start_tt2000_ns(r.start);
  msg.set_end_tt2000_ns(r.end);
  for (double f : r.psd.frequencyHz) msg.add_frequency_hz(f);
  for (double p : r.psd.psd[0]) msg.add_psd_x_nt2_per_hz(p);
  for (double p : r.psd.psd[1]) msg.add_psd_y_nt2_per_hz(p);
  for (double p : r.psd.psd[2]) msg.add_psd_z_nt2_per_hz(p);
  msg.set_averaged_segments(static_cast<std::uint32_t>(r.psd.segments));
  msg.set_nfft(static_cast<std::uint32_t>(r.nfft));
  msg.set_window("hann, 50% overlap");
  OutgoingMessage m;
  m.topic = topicSpectra_;
  m.sequence = lastSequence_;
  msg.SerializeToString(&m.payload);
  out.push_back(std::move(m));
}

void MessageBuilder::flushSpectra(std::vector<OutgoingMessage>& out) {
  for (const auto& r : spectraDone_) spectra(r, out);
  spectraDone_.clear();
}

void MessageBuilder::event(const pipeline::PipelineEvent& e, std::vector<OutgoingMessage>& out) {
  auto emit = [&](v1::EventKind kind, auto&& fill) {
    v1::Event msg;
    header(msg.mutable_header(), topicEvent_, e.firstSampleIndex, e.time, e.rate);
    msg.set_kind(kind);
    msg.set_tt2000_ns(e.time);
    msg.set_segment(e.segment);
    msg.set_reason(e.reason);
    fill(msg);
    OutgoingMessage m;
    m.topic = topicEvent_;
    m.sequence = lastSequence_;
    msg.SerializeToString(&m.payload);
    out.push_back(std::move(m));
  };
  switch (e.kind) {
    case pipeline::EventKind::kSegmentStart: {
      std::optional<std::pair<std::string, std::string>> previousIds;
      if (nextIds_) {
        previousIds.emplace(ctx_.calibrationIdNbr, ctx_.calibrationIdHbr);
        ctx_.calibrationIdNbr = std::move(nextIds_->first);
        ctx_.calibrationIdHbr = std::move(nextIds_->second);
        nextIds_.reset();
        applied_ = previousIds;
      }
      emit(v1::SEGMENT_START, [&](v1::Event& m) { m.set_previous_rate(toProto(e.previousRate)); });
      if (previousIds) calibrationChange(e, *previousIds, out);
      // A gap: any segment start but the first, one after an idle flush whose packet follows on
      // (nothing missing) and one after a replay seek (asked for, nothing lost), except a rate
      // change that continues the timeline (its first sample within 40 ms, one NBR period, of where
      // the previous rate would have put it).
      if (e.start && e.start->reason != telemetry::SegmentStartReason::kFirst &&
          e.start->reason != telemetry::SegmentStartReason::kAfterIdle &&
          e.start->reason != telemetry::SegmentStartReason::kSeek &&
          !(e.start->reason == telemetry::SegmentStartReason::kRateChange &&
            !e.start->missingSamples.value_or(0) &&
            std::abs(e.start->gapNs) < 1'000'000'000LL / core::sampleRateHz(core::BitRate::kNbr))) {
        emit(v1::GAP, [&](v1::Event& m) {
          if (e.start->missingSamples) m.set_missing_samples(*e.start->missingSamples);
          if (e.start->missingPackets) m.set_missing_packets(*e.start->missingPackets);
          m.set_previous_rate(toProto(e.previousRate));
          m.set_detail("gap " + std::to_string(static_cast<double>(e.start->gapNs) * 1e-9) + " s");
        });
      }
      break;
    }
    case pipeline::EventKind::kSegmentEnd:
      emit(v1::SEGMENT_END, [&](v1::Event& m) { m.set_samples(e.samples); });
      break;
    case pipeline::EventKind::kModeChange:
      emit(v1::MODE_CHANGE, [&](v1::Event& m) { m.set_previous_rate(toProto(e.previousRate)); });
      break;
    case pipeline::EventKind::kAttitudeUpdate:
      emit(v1::ATTITUDE_UPDATE, [&](v1::Event& m) {
        m.set_ra_deg(e.raDeg);
        m.set_dec_deg(e.decDeg);
      });
      break;
    case pipeline::EventKind::kSunPulseRejected:
      emit(v1::SUN_PULSE_REJECTED, [](v1::Event&) {});
      break;
    case pipeline::EventKind::kSpinModelStart:
      emit(v1::SPIN_MODEL_START, [](v1::Event&) {});
      break;
  }
}

void MessageBuilder::setNextCalibrationIds(std::string nbr, std::string hbr) {
  nextIds_.emplace(std::move(nbr), std::move(hbr));
}

std::optional<std::pair<std::string, std::string>> MessageBuilder::takeAppliedCalibration() {
  return std::exchange(applied_, std::nullopt);
}

// One CALIBRATION_CHANGE per rate whose id changed, stamped like the segment start it follows.
void MessageBuilder::calibrationChange(const pipeline::PipelineEvent& e,
                                       const std::pair<std::string, std::string>& previous,
                                       std::vector<OutgoingMessage>& out) {
  for (const auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const bool nbr = rate == core::BitRate::kNbr;
    const std::string& before = nbr ? previous.first : previous.second;
    const std::string& now = nbr ? ctx_.calibrationIdNbr : ctx_.calibrationIdHbr;
    if (before == now) continue;
    v1::Event msg;
    header(msg.mutable_header(), topicEvent_, e.firstSampleIndex, e.time, rate);
    msg.set_kind(v1::CALIBRATION_CHANGE);
    msg.set_tt2000_ns(e.time);
    msg.set_segment(e.segment);
    msg.set_reason(std::string(core::bitRateName(rate)));
    msg.set_previous_calibration_id(before);
    msg.set_calibration_id(now);
    msg.set_detail("configuration reloaded (SIGHUP): " + std::string(core::bitRateName(rate)) +
                   " calibration " + before + " -> " + now + " from segment " +
                   std::to_string(e.segment));
    OutgoingMessage m;
    m.topic = topicEvent_;
    m.sequence = lastSequence_;
    msg.SerializeToString(&m.payload);
    out.push_back(std::move(m));
  }
}

void MessageBuilder::rejection(const std::string& reason, std::uint32_t apid,
                               std::uint64_t countSoFar, std::vector<OutgoingMessage>& out) {
  v1::Event msg;
  header(msg.mutable_header(), topicEvent_, 0, 0, rate_.value_or(core::BitRate::kNbr));
  msg.set_kind(v1::PACKET_REJECTED);
  msg.set_reason(reason);
  msg.set_apid(apid);
  msg.set_count(countSoFar);
  OutgoingMessage m;
  m.topic = topicEvent_;
  m.sequence = lastSequence_;
  m.deterministic = false;
  msg.SerializeToString(&m.payload);
  out.push_back(std::move(m));
}

void MessageBuilder::runStart(const std::string& reason, std::vector<OutgoingMessage>& out) {
  v1::Event msg;
  header(msg.mutable_header(), topicEvent_, 0, 0, rate_.value_or(core::BitRate::kNbr));
  msg.set_kind(v1::RUN_START);
  msg.set_reason("new_run");
  msg.set_detail(reason);
  OutgoingMessage m;
  m.topic = topicEvent_;
  m.sequence = lastSequence_;
  m.deterministic = false;  // once per process start, not re-made by a journal re-run
  msg.SerializeToString(&m.payload);
  out.push_back(std::move(m));
}

void MessageBuilder::add(const pipeline::PipelineOutput& po, bool cutBlocks,
                         std::vector<OutgoingMessage>& out) {
  // Events first when they open a segment (so a subscriber sees SEGMENT_START before its samples);
  // segment ends close the blocks. Events and samples of one output are in time order already, so
  // handle starts/ends around the samples they bracket.
  std::size_t si = 0;
  const auto& samples = po.samples;
  auto flushSamplesUpTo = [&](std::uint64_t endIndex) {
    for (; si < samples.size() && samples[si].sampleIndex < endIndex; ++si) {
      const pipeline::CalibratedSample& s = samples[si];
      rate_ = s.rate;
      addSample(*sr2_, s, s.bSr2.v, out);
      if (output_.publishGse && !(s.flags & (core::kAttitudeMissing | core::kNoSpinModel)))
        addSample(*gse_, s, s.bGse.v, out);
      // DC field at its cadence.
      if (dcCadence_.take(s)) {
        v1::DcField dc;
        header(dc.mutable_header(), topicDc_, s.sampleIndex, s.time, s.rate);
        dc.set_tt2000_ns(s.time);
        dc.set_bx_sr2_nt(s.dcSr2.x());
        dc.set_by_sr2_nt(s.dcSr2.y());
        dc.set_b_perp_nt(s.bPerpNt());
        dc.set_phase_deg(s.dcPhaseRad() * kDeg);
        dc.set_theta_deg(s.thetaRad * kDeg);
        dc.set_spin_period_s(s.spinPeriodS);
        dc.set_quality(s.flags);
        OutgoingMessage m;
        m.topic = topicDc_;
        m.sequence = lastSequence_;
        dc.SerializeToString(&m.payload);
        out.push_back(std::move(m));
        lastBPerp_ = s.bPerpNt();
        lastSpinPeriod_ = s.spinPeriodS;
      }
      // Spectra: Welch over each interval of the SR2 waveform (pipeline::SpectraAccumulator).
      spectra_.add(s, spectraDone_);
      flushSpectra(out);
    }
  };
  for (const pipeline::PipelineEvent& e : po.events) {
    if (e.kind == pipeline::EventKind::kSegmentEnd) {
      flushSamplesUpTo(e.firstSampleIndex + e.samples);
      closeBlock(*sr2_, out);
      closeBlock(*gse_, out);
      spectra_.endSegment(samples.empty() || si == 0 ? e.time : samples[si - 1].time, spectraDone_);
      flushSpectra(out);
    } else if (e.kind == pipeline::EventKind::kSegmentStart) {
      flushSamplesUpTo(e.firstSampleIndex);
    }
    event(e, out);
  }
  flushSamplesUpTo(std::numeric_limits<std::uint64_t>::max());
  if (cutBlocks) {
    closeBlock(*sr2_, out);
    closeBlock(*gse_, out);
  }
}

void MessageBuilder::finish(std::vector<OutgoingMessage>& out) {
  closeBlock(*sr2_, out);
  closeBlock(*gse_, out);
}

}  // namespace staff::transport
