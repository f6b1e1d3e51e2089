// Scenario files: text-format proto/staff/v1/scenario.proto to simulation::ScenarioSpec, with the
// file and line of any value that cannot be used (like transport/DaemonConfig.cpp).
#include "staff/ScenarioFile.hpp"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "config/DaemonConfig.hpp"
#include "config/TextFormatLocation.hpp"
#include "core/Error.hpp"
#include "staff/v1/scenario.pb.h"

namespace staff::cli {
namespace {

namespace pb = google::protobuf;

struct Collector : pb::io::ErrorCollector {
  std::string first;
  int line = 0, column = 0;
  void AddError(int l, pb::io::ColumnNumber c, const std::string& message) override {
    if (first.empty()) {
      first = message;
      line = l + 1;
      column = c + 1;
    }
  }
  void AddWarning(int, pb::io::ColumnNumber, const std::string&) override {}
};

// "waves[1].frequency_hz" -> {("waves", 1), ("frequency_hz", -1)}.
std::vector<std::pair<std::string, int>> splitPath(const std::string& dotted) {
  std::vector<std::pair<std::string, int>> path;
  std::stringstream ss(dotted);
  std::string part;
  while (std::getline(ss, part, '.')) {
    int index = -1;
    const auto bracket = part.find('[');
    if (bracket != std::string::npos) {
      index = std::stoi(part.substr(bracket + 1));
      part = part.substr(0, bracket);
    }
    path.emplace_back(part, index);
  }
  return path;
}

// The line and column where the deepest written part of `dotted` is.
std::pair<int, int> locate(const pb::TextFormat::ParseInfoTree& tree, const std::string& dotted) {
  return transport::textFormatLocation(v1::Scenario::descriptor(), &tree, splitPath(dotted));
}

Eigen::Vector3d vec(const v1::SimVector3& v) {
  return {v.x(), v.y(), v.z()};
}

core::BitRate rateOf(v1::Rate r, const std::string& field) {
  if (r == v1::HBR) return core::BitRate::kHbr;
  if (r == v1::NBR || r == v1::RATE_UNSPECIFIED) return core::BitRate::kNbr;
  throw core::ConfigError(field, "unknown rate", "write NBR or HBR");
}

// name, spacecraft, rates, duration, start and seed.
void readRun(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  s.name = in.name();
  s.description = in.description();
  s.spacecraft = static_cast<int>(in.spacecraft());
  s.rate = rateOf(in.rate(), "rate");
  for (int i = 0; i < in.rate_changes_size(); ++i) {
    const auto& c = in.rate_changes(i);
    s.rateChanges.push_back(
        {c.at_s(), rateOf(c.rate(), "rate_changes[" + std::to_string(i) + "].rate")});
  }
  s.durationS = in.duration_s();
  if (in.start_utc().empty())
    throw core::ConfigError("start_utc", "is missing", "write start_utc: \"2001-09-23T10:00:00Z\"");
  const auto start = core::parseUtcIso(in.start_utc());
  if (!start)
    throw core::ConfigError("start_utc", "is not a UTC time of 1972-2100",
                            "write start_utc: \"2001-09-23T10:00:00Z\"");
  s.start = *start;
  s.seed = in.seed();
}

// spin: the period, its drift, the first pulse, jitter and dropouts.
void readSpin(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  const auto& sp = in.spin();
  if (sp.has_period_s()) s.spin.periodS = sp.period_s();
  s.spin.periodDriftSPerS = sp.period_drift_s_per_s();
  if (sp.has_first_pulse_s()) s.spin.firstPulseS = sp.first_pulse_s();
  s.spin.jitterRmsS = sp.jitter_rms_s();
  s.spin.dropoutProbability = sp.dropout_probability();
}

// attitude: the spin axis and its changes.
void readAttitude(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  const auto& at = in.attitude();
  s.attitude.raDeg = at.ra_deg();
  if (at.has_dec_deg()) s.attitude.decDeg = at.dec_deg();
  if (at.has_packet_interval_s()) s.attitude.packetIntervalS = at.packet_interval_s();
  for (const auto& c : at.changes())
    s.attitude.changes.push_back({c.at_s(), c.ra_deg(), c.dec_deg()});
}

// dc_field: the level, rotation, reversal and ramps.
void readDcField(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  const auto& dc = in.dc_field();
  s.dcField.levelGseNt = vec(dc.level_gse_nt());
  s.dcField.rotationRateDegPerS = dc.rotation_rate_deg_per_s();
  if (dc.has_rotation_axis_gse()) s.dcField.rotationAxisGse = vec(dc.rotation_axis_gse());
  if (dc.has_reversal()) {
    simulation::ReversalSpec r;
    r.atS = dc.reversal().at_s();
    r.durationS = dc.reversal().duration_s();
    if (dc.reversal().has_after_scale()) r.afterScale = dc.reversal().after_scale();
    s.dcField.reversal = r;
  }
  for (const auto& r : dc.ramps()) {
    simulation::RampSpec o;
    o.atS = r.at_s();
    o.durationS = r.duration_s();
    o.changeGseNt = vec(r.change_gse_nt());
    o.shape = r.shape() == v1::SimDcRamp::TANH ? simulation::RampShape::kTanh
                                               : simulation::RampShape::kLinear;
    s.dcField.ramps.push_back(o);
  }
}

// waves: one WaveSpec each.
void readWaves(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  for (const auto& w : in.waves()) {
    simulation::WaveSpec o;
    o.name = w.name();
    o.frequencyHz = w.frequency_hz();
    o.amplitudeNt = w.amplitude_nt();
    switch (w.polarisation()) {
      case v1::SimWave::LEFT:
        o.polarisation = simulation::Polarisation::kLeft;
        break;
      case v1::SimWave::RIGHT:
        o.polarisation = simulation::Polarisation::kRight;
        break;
      default:
        o.polarisation = simulation::Polarisation::kLinear;
        break;
    }
    o.thetaKbDeg = w.theta_kb_deg();
    o.phiDeg = w.phi_deg();
    o.oscillationAngleDeg = w.oscillation_angle_deg();
    o.phaseDeg = w.phase_deg();
    o.startS = w.start_s();
    o.stopS = w.stop_s();
    o.rampS = w.ramp_s();
    s.waves.push_back(o);
  }
}

// turbulence.
void readTurbulence(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  const auto& tu = in.turbulence();
  s.turbulence.levelAt1HzNt2PerHz = tu.level_at_1hz_nt2_per_hz();
  if (tu.has_index()) s.turbulence.index = tu.index();
  if (tu.has_f_min_hz()) s.turbulence.fMinHz = tu.f_min_hz();
  s.turbulence.fMaxHz = tu.f_max_hz();
  if (tu.has_tones_per_decade())
    s.turbulence.tonesPerDecade = static_cast<int>(tu.tones_per_decade());
}

// sensor_noise.
void readSensorNoise(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  const auto& no = in.sensor_noise();
  if (no.has_scale()) s.sensorNoise.scale = no.scale();
  if (no.has_floor_nt_per_sqrt_hz()) s.sensorNoise.floorNtPerSqrtHz = no.floor_nt_per_sqrt_hz();
  if (no.has_knee_hz()) s.sensorNoise.kneeHz = no.knee_hz();
}

// telemetry: packet loss, compression, packet size.
void readTelemetry(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  const auto& te = in.telemetry();
  s.telemetry.packetLossProbability = te.packet_loss_probability();
  switch (te.compression()) {
    case v1::SimTelemetry::COARSE_DELTA12:
      s.telemetry.compression = telemetry::Compression::kCoarseDelta12;
      break;
    case v1::SimTelemetry::RAW16:
      s.telemetry.compression = telemetry::Compression::kRaw16;
      break;
    default:
      s.telemetry.compression = telemetry::Compression::kDelta12;
      break;
  }
  if (te.coarse_shift() != 0) s.telemetry.coarseShift = static_cast<int>(te.coarse_shift());
  s.telemetry.samplesPerPacket = static_cast<int>(te.samples_per_packet());
}

// instrument: the transfer function and the oversampling.
void readInstrument(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  const auto& ins = in.instrument();
  s.instrument.transfer = ins.transfer_function() == v1::SimInstrument::OFF
                              ? simulation::TransferMode::kOff
                              : simulation::TransferMode::kModel;
  if (ins.has_oversampling()) s.instrument.oversampling = static_cast<int>(ins.oversampling());
  if (ins.has_oversampling() && ins.oversampling() == 0)
    throw core::ConfigError("instrument.oversampling", "must be 1..64",
                            "leave it out for the default");
}

// fgm: the FGM vector packets (ICD 10), when the section is there.
void readFgm(const v1::Scenario& in, simulation::ScenarioSpec& s) {
  if (in.has_fgm()) {
    const auto& f = in.fgm();
    s.fgm.enabled = true;
    if (f.has_period_us()) s.fgm.periodUs = f.period_us();
    if (f.has_period_us() && f.period_us() == 0)
      throw core::ConfigError("fgm.period_us", "must be 1..4000000 (ICD 10: > 0)",
                              "leave it out for 44643 (22.4 Hz)");
    s.fgm.vectorsPerPacket =
        static_cast<int>(std::min<std::uint32_t>(f.vectors_per_packet(), 1u << 30));
    s.fgm.noiseRmsNt = vec(f.noise_rms_nt());
    s.fgm.offsetNt = vec(f.offset_nt());
    s.fgm.gainError = vec(f.gain_error());
    s.fgm.timingErrorS = vec(f.timing_error_s());
    s.fgm.spinPhaseErrorDeg = f.spin_phase_error_deg();
  }
}

// The sections one after the other, always in this order: the first unusable value met is the one
// the error names.
simulation::ScenarioSpec toSpec(const v1::Scenario& in) {
  simulation::ScenarioSpec s;
  readRun(in, s);
  readSpin(in, s);
  readAttitude(in, s);
  readDcField(in, s);
  readWaves(in, s);
  readTurbulence(in, s);
  readSensorNoise(in, s);
  readTelemetry(in, s);
  readInstrument(in, s);
  readFgm(in, s);
  return s;
}

}  // namespace

simulation::ScenarioSpec loadScenario(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw transport::ConfigFileError(path, 0, 0, "cannot read the scenario file", "check the path");
  std::stringstream ss;
  ss << in.rdbuf();
  v1::Scenario proto;
  pb::TextFormat::Parser parser;
  Collector errors;
  parser.RecordErrorsTo(&errors);
  pb::TextFormat::ParseInfoTree tree;
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(ss.str(), &proto))
    throw transport::ConfigFileError(
        path, errors.line, errors.column, errors.first.empty() ? "cannot parse" : errors.first,
        "see proto/staff/v1/scenario.proto for the fields, config/scenarios/ for examples");
  try {
    simulation::ScenarioSpec spec = toSpec(proto);
    spec.validate();
    return spec;
  } catch (const core::ConfigError& e) {
    const auto [line, column] = locate(tree, e.field());
    throw transport::ConfigFileError(path, line, column, e.field() + ": " + e.problem(), e.fix());
  }
}

}  // namespace staff::cli
