// Protobuf mapping of the science monitors' results.
#include "daemon/MonitorMessages.hpp"

#include <cmath>

#include "config/Topics.hpp"

namespace staff::transport {
namespace {

void fill(v1::XcalStatistics* p, const monitors::XcalStatistics& s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  p->set_window_s(s.windowS);
  p->set_ratio_mean(s.ratio.count > 0 ? s.ratio.mean : nan);
  p->set_ratio_sigma(s.ratio.count > 1 ? s.ratio.sigma : nan);
  p->set_ratio_count(s.ratio.count);
  p->set_phase_mean_deg(s.phaseDeg.count > 0 ? s.phaseDeg.mean : nan);
  p->set_phase_sigma_deg(s.phaseDeg.count > 1 ? s.phaseDeg.sigma : nan);
  p->set_phase_count(s.phaseDeg.count);
}

template <class M>
bool restampAs(OutgoingMessage& m, std::uint64_t sequence) {
  M msg;
  if (!msg.ParseFromString(m.payload)) return true;  // ours, but not readable: left as it is
  msg.mutable_header()->set_sequence(sequence);
  m.payload.clear();
  msg.SerializeToString(&m.payload);
  m.sequence = sequence;
  return true;
}

}  // namespace

v1::XcalVerdict toProto(monitors::DcVerdict v) {
  switch (v) {
    case monitors::DcVerdict::kSelected:
      return v1::XCAL_SELECTED;
    case monitors::DcVerdict::kStaffFlagged:
      return v1::XCAL_STAFF_FLAGGED;
    case monitors::DcVerdict::kSpinUnstable:
      return v1::XCAL_SPIN_UNSTABLE;
    case monitors::DcVerdict::kNoFgm:
      return v1::XCAL_NO_FGM;
    case monitors::DcVerdict::kFgmInvalid:
      return v1::XCAL_FGM_INVALID;
    case monitors::DcVerdict::kFgmSparse:
      return v1::XCAL_FGM_SPARSE;
    case monitors::DcVerdict::kLowBPerp:
      return v1::XCAL_LOW_B_PERP;
    case monitors::DcVerdict::kDropped:
      return v1::XCAL_DROPPED;
  }
  return v1::XCAL_VERDICT_UNSPECIFIED;
}

v1::XcalBandVerdict toProto(monitors::BandVerdict v) {
  switch (v) {
    case monitors::BandVerdict::kCompared:
      return v1::XCAL_BAND_COMPARED;
    case monitors::BandVerdict::kNoSignal:
      return v1::XCAL_BAND_NO_SIGNAL;
    case monitors::BandVerdict::kStaffCoverage:
      return v1::XCAL_BAND_STAFF_COVERAGE;
    case monitors::BandVerdict::kFgmCoverage:
      return v1::XCAL_BAND_FGM_COVERAGE;
  }
  return v1::XCAL_BAND_VERDICT_UNSPECIFIED;
}

v1::PolarisationSense toProto(monitors::PolarisationSense s) {
  switch (s) {
    case monitors::PolarisationSense::kRight:
      return v1::RIGHT_HANDED;
    case monitors::PolarisationSense::kLeft:
      return v1::LEFT_HANDED;
    case monitors::PolarisationSense::kUndetermined:
      return v1::POLARISATION_SENSE_UNSPECIFIED;
  }
  return v1::POLARISATION_SENSE_UNSPECIFIED;
}

MonitorMessages::MonitorMessages(int spacecraft, HeaderContext context, TopicSequencer& sequencer)
    : sc_(spacecraft),
      ctx_(std::move(context)),
      sequencer_(&sequencer),
      topicXcal_(spacecraftTopic(spacecraft, "xcal")),
      topicWaves_(spacecraftTopic(spacecraft, "waves")),
      topicNoise_(spacecraftTopic(spacecraft, "noise")) {}

void MonitorMessages::header(v1::Header* h, const std::string& topic, core::Tt2000Ns firstTime,
                             core::BitRate rate) {
  lastSequence_ = sequencer_->next(topic);
  stampHeader(h, sc_, ctx_, lastSequence_, firstTime, rate);
}

void MonitorMessages::push(const std::string& topic, const google::protobuf::Message& msg,
                           std::vector<OutgoingMessage>& out) {
  OutgoingMessage m;
  m.topic = topic;
  m.sequence = lastSequence_;
  msg.SerializeToString(&m.payload);
  out.push_back(std::move(m));
}

void MonitorMessages::add(const monitors::MonitorStageOutput& r,
                          const monitors::MonitorStage& stage, std::vector<OutgoingMessage>& out) {
  if (!r.dc.empty() || !r.bands.empty()) xcal(r, stage, out);
  for (const auto& c : r.cells) waves(c, stage, out);
  for (const auto& n : r.noise) noise(n, out);
}

void MonitorMessages::xcal(const monitors::MonitorStageOutput& r,
                           const monitors::MonitorStage& stage, std::vector<OutgoingMessage>& out) {
  v1::CrossCalibration msg;
  const core::Tt2000Ns first = !r.dc.empty() ? r.dc.front().time : r.bands.front().intervalStart;
  // The DC estimates are those of the NBR or HBR waveform alike (1 per cadence): NBR's header.
  header(msg.mutable_header(), topicXcal_, first, core::BitRate::kNbr);
  for (const auto& d : r.dc) {
    auto* e = msg.add_dc();
    e->set_tt2000_ns(d.time);
    e->set_verdict(toProto(d.verdict));
    e->set_fgm_vectors(static_cast<std::uint32_t>(d.fgmVectors));
    e->set_staff_b_perp_nt(d.staffBPerpNt);
    e->set_fgm_b_perp_nt(d.fgmBPerpNt);
    e->set_ratio(d.ratio);
    e->set_staff_phase_deg(d.staffPhaseDeg);
    e->set_fgm_phase_deg(d.fgmPhaseDeg);
    e->set_phase_difference_deg(d.phaseDifferenceDeg);
  }
  const monitors::CrossCalibration& x = stage.xcal();
  const auto& bands = x.config().waveform.bands;
  for (std::size_t w = 0; w < x.windows(); ++w) fill(msg.add_dc_statistics(), x.dcStatistics(w));
  for (const auto& b : r.bands) {
    auto* e = msg.add_bands();
    e->set_start_tt2000_ns(b.intervalStart);
    e->set_end_tt2000_ns(b.intervalEnd);
    e->set_band(static_cast<std::uint32_t>(b.band));
    if (b.band >= 0 && static_cast<std::size_t>(b.band) < bands.size()) {
      e->set_low_hz(bands[static_cast<std::size_t>(b.band)].lowHz);
      e->set_high_hz(bands[static_cast<std::size_t>(b.band)].highHz);
    }
    e->set_verdict(toProto(b.verdict));
    e->set_bins(static_cast<std::uint32_t>(b.binsWithSignal));
    e->set_amplitude_ratio(b.amplitudeRatio);
    e->set_phase_deg(b.phaseDeg);
    e->set_coherence(b.coherence);
    e->set_staff_psd_nt2_per_hz(b.staffPsdNt2PerHz);
    e->set_fgm_psd_nt2_per_hz(b.fgmPsdNt2PerHz);
  }
  for (std::size_t b = 0; b < bands.size(); ++b)
    for (std::size_t w = 0; w < x.windows(); ++w) {
      auto* e = msg.add_band_statistics();
      e->set_band(static_cast<std::uint32_t>(b));
      e->set_low_hz(bands[b].lowHz);
      e->set_high_hz(bands[b].highHz);
      fill(e->mutable_statistics(), x.bandStatistics(b, w));
    }
  for (std::size_t v = 0; v < monitors::kDcVerdictCount; ++v) {
    const auto verdict = static_cast<monitors::DcVerdict>(v);
    (*msg.mutable_verdicts())[monitors::dcVerdictName(verdict)] = x.verdictCount(verdict);
  }
  push(topicXcal_, msg, out);
}

void MonitorMessages::waves(const monitors::PolarisationCell& c,
                            const monitors::MonitorStage& stage,
                            std::vector<OutgoingMessage>& out) {
  v1::WavePolarisation msg;
  const auto& cfg = stage.config();
  const core::BitRate rate =
      cfg.spectral.sampleRateHz == 450.0 ? core::BitRate::kHbr : core::BitRate::kNbr;
  header(msg.mutable_header(), topicWaves_, c.start, rate);
  msg.set_start_tt2000_ns(c.start);
  msg.set_end_tt2000_ns(c.end);
  msg.set_bin_hz(c.binHz);
  msg.set_nfft(static_cast<std::uint32_t>(cfg.spectral.nfft));
  msg.set_averaged_segments(static_cast<std::uint32_t>(cfg.spectral.averages));
  msg.set_min_psd_nt2_per_hz(cfg.polarisation.minPsdNt2PerHz);
  msg.set_have_b0(c.haveB0);
  msg.set_b0_x_sr2_nt(c.b0Sr2.x());
  msg.set_b0_y_sr2_nt(c.b0Sr2.y());
  msg.set_b0_z_sr2_nt(c.b0Sr2.z());
  for (std::size_t k = 0; k < c.bins.size(); ++k) {
    const monitors::WaveParameters& p = c.bins[k];
    msg.add_psd_trace_nt2_per_hz(p.psdTraceNt2PerHz);
    if (!p.analysed) continue;
    msg.add_bin(static_cast<std::uint32_t>(k));
    msg.add_frequency_hz(p.frequencyHz);
    msg.add_planarity(p.planarity);
    msg.add_ellipticity(p.ellipticity);
    msg.add_sense(toProto(p.sense));
    msg.add_k_x_sr2(p.k.x());
    msg.add_k_y_sr2(p.k.y());
    msg.add_k_z_sr2(p.k.z());
    msg.add_theta_kb_deg(p.thetaKbDeg);
    msg.add_phi_deg(p.phiDeg);
  }
  push(topicWaves_, msg, out);
}

void MonitorMessages::noise(const monitors::NoiseResult& n, std::vector<OutgoingMessage>& out) {
  v1::NoiseFloor msg;
  header(msg.mutable_header(), topicNoise_, n.start, n.rate);
  msg.set_start_tt2000_ns(n.start);
  msg.set_end_tt2000_ns(n.end);
  msg.set_spectra(static_cast<std::uint32_t>(n.frames));
  msg.set_averaged_segments(static_cast<std::uint32_t>(n.segments));
  constexpr std::uint8_t kExcess = monitors::kExcessX | monitors::kExcessY | monitors::kExcessZ;
  constexpr std::uint8_t kIncrease =
      monitors::kIncreaseX | monitors::kIncreaseY | monitors::kIncreaseZ;
  for (const auto& b : n.bands) {
    auto* e = msg.add_bands();
    if (b.band >= 0 && static_cast<std::size_t>(b.band) < n.bandLimits.size()) {
      e->set_low_hz(n.bandLimits[static_cast<std::size_t>(b.band)].lowHz);
      e->set_high_hz(n.bandLimits[static_cast<std::size_t>(b.band)].highHz);
    }
    e->set_ratio_x(b.ratio[0]);
    e->set_ratio_y(b.ratio[1]);
    e->set_ratio_z(b.ratio[2]);
    e->set_baseline_x(b.baseline[0]);
    e->set_baseline_y(b.baseline[1]);
    e->set_baseline_z(b.baseline[2]);
    e->set_excess((b.flags & kExcess) != 0);
    e->set_increase((b.flags & kIncrease) != 0);
    e->set_flags(b.flags);
  }
  for (const auto& l : n.lines) {
    auto* e = msg.add_lines();
    e->set_frequency_hz(l.frequencyHz);
    e->set_peak_ratio(l.peakRatio);
    e->set_excess_power_nt2(l.excessPowerNt2);
    e->set_width_bins(static_cast<std::uint32_t>(l.widthBins));
    e->set_components(l.components);
  }
  msg.set_lines_dropped(static_cast<std::uint32_t>(n.linesDropped));
  msg.set_flagged(n.anyFlag());
  push(topicNoise_, msg, out);
}

bool MonitorMessages::restamp(OutgoingMessage& m, std::uint64_t sequence) {
  switch (topicKind(m.topic)) {
    case TopicKind::kXcal:
      return restampAs<v1::CrossCalibration>(m, sequence);
    case TopicKind::kWaves:
      return restampAs<v1::WavePolarisation>(m, sequence);
    case TopicKind::kNoise:
      return restampAs<v1::NoiseFloor>(m, sequence);
    default:
      return false;
  }
}

}  // namespace staff::transport
