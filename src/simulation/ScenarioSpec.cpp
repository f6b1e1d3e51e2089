// ScenarioSpec validation: every message names the scenario.proto field and the fix.
#include "simulation/ScenarioSpec.hpp"

#include <algorithm>
#include <cmath>

#include "core/Error.hpp"

namespace staff::simulation {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& problem,
                      const std::string& fix) {
  throw core::ConfigError(field, problem, fix);
}

bool finite(double v) {
  return std::isfinite(v);
}

std::string at(const std::string& list, std::size_t i) {
  return list + "[" + std::to_string(i) + "]";
}

}  // namespace

double SensorNoiseSpec::amplitudeDensity(double frequencyHz) const {
  const double f = std::max(std::abs(frequencyHz), 0.01);
  return scale * floorNtPerSqrtHz * std::sqrt(1.0 + (kneeHz / f) * (kneeHz / f));
}

double RampSpec::fraction(double tS) const {
  if (shape == RampShape::kTanh)
    return 0.5 * (1.0 + std::tanh((tS - atS - 0.5 * durationS) / (0.25 * durationS)));
  return std::clamp((tS - atS) / durationS, 0.0, 1.0);
}

int TelemetrySpec::samplesPerPacketAt(core::BitRate rate) const {
  return samplesPerPacket > 0 ? samplesPerPacket : static_cast<int>(core::sampleRateHz(rate));
}

int InstrumentSpec::oversamplingAt(core::BitRate rate) const {
  if (oversampling > 0) return oversampling;
  return rate == core::BitRate::kNbr ? 8 : 4;
}

// Long: one check per field of the scenario, each with its message and fix beside it; a list, not
// logic.
void ScenarioSpec::validate() const {
  if (spacecraft < 1 || spacecraft > 4)
    bad("spacecraft", "must be 1..4", "write spacecraft: 1 (or 2, 3, 4)");
  if (!finite(durationS) || durationS <= 0.0 || durationS > 30 * 86400.0)
    bad("duration_s", "must be > 0 and at most 30 days", "write duration_s: 300");
  if (!core::tt2000ToCuc(start) ||
      !core::tt2000ToCuc(start + static_cast<core::Tt2000Ns>(durationS * 1e9)))
    bad("start_utc", "the scenario lies outside the CUC time range (1958-2094)",
        "write a start such as \"2001-09-23T10:00:00Z\"");
  double previous = 0.0;
  std::vector<core::BitRate> rates{rate};
  for (std::size_t i = 0; i < rateChanges.size(); ++i) {
    const RateChange& c = rateChanges[i];
    if (!finite(c.atS) || c.atS <= previous || c.atS >= durationS)
      bad(at("rate_changes", i) + ".at_s",
          "must lie inside the scenario, after the previous change",
          "write strictly increasing times between 0 and duration_s");
    previous = c.atS;
    rates.push_back(c.rate);
  }

  if (!finite(spin.periodS) || spin.periodS < 0.5 || spin.periodS > 60.0)
    bad("spin.period_s", "must be 0.5..60 s (what the pipeline's spin model accepts)",
        "write period_s: 4");
  if (!finite(spin.periodDriftSPerS) ||
      std::abs(spin.periodDriftSPerS) * durationS > 0.5 * spin.periodS)
    bad("spin.period_drift_s_per_s", "changes the period by more than half over the scenario",
        "write a drift of a few 1e-6 s/s or less");
  const double endPeriod = spin.periodS + spin.periodDriftSPerS * durationS;
  if (endPeriod < 0.5 || endPeriod > 60.0)
    bad("spin.period_drift_s_per_s", "takes the period outside 0.5..60 s", "write a smaller drift");
  if (!finite(spin.firstPulseS) || spin.firstPulseS < 0.0 || spin.firstPulseS >= spin.periodS)
    bad("spin.first_pulse_s", "must be in [0, period_s)", "write first_pulse_s: 0.37");
  if (!finite(spin.jitterRmsS) || spin.jitterRmsS < 0.0 || spin.jitterRmsS > spin.periodS / 1000.0)
    bad("spin.jitter_rms_s", "must be >= 0 and below period / 1000",
        "write jitter_rms_s: 2e-5 (the spin model tolerates 0.1 deg of phase, 1.1 ms at 4 s)");
  if (!finite(spin.dropoutProbability) || spin.dropoutProbability < 0.0 ||
      spin.dropoutProbability > 0.5)
    bad("spin.dropout_probability", "must be 0..0.5", "write dropout_probability: 0.01");

  auto checkAngles = [](const std::string& prefix, double ra, double dec) {
    if (!finite(ra))
      bad(prefix + "ra_deg", "is not a finite number", "write degrees, e.g. ra_deg: 270");
    if (!finite(dec) || std::abs(dec) > 90.0)
      bad(prefix + "dec_deg", "must be -90..90", "write dec_deg: -65");
  };
  checkAngles("attitude.", attitude.raDeg, attitude.decDeg);
  previous = 0.0;
  for (std::size_t i = 0; i < attitude.changes.size(); ++i) {
    const AttitudeChange& c = attitude.changes[i];
    const std::string p = at("attitude.changes", i) + ".";
    if (!finite(c.atS) || c.atS <= previous || c.atS >= durationS)
      bad(p + "at_s", "must lie inside the scenario, after the previous change",
          "write increasing times < duration_s");
    previous = c.atS;
    checkAngles(p, c.raDeg, c.decDeg);
  }
  if (!finite(attitude.packetIntervalS) || attitude.packetIntervalS < 1.0)
    bad("attitude.packet_interval_s", "must be >= 1 s", "write packet_interval_s: 60");

  if (!dcField.levelGseNt.allFinite() || dcField.levelGseNt.norm() > 65000.0)
    bad("dc_field.level_gse_nt", "must be finite, |B| <= 65000 nT",
        "write level_gse_nt { x: 20 y: -5 z: 10 }");
  if (!finite(dcField.rotationRateDegPerS) || std::abs(dcField.rotationRateDegPerS) > 10.0)
    bad("dc_field.rotation_rate_deg_per_s", "must be finite and at most 10 deg/s (a slow rotation)",
        "write rotation_rate_deg_per_s: 0.01");
  if (!dcField.rotationAxisGse.allFinite() || dcField.rotationAxisGse.norm() == 0.0)
    bad("dc_field.rotation_axis_gse", "must be a non-zero finite vector",
        "write rotation_axis_gse { z: 1 }");
  if (dcField.reversal) {
    const ReversalSpec& r = *dcField.reversal;
    if (!finite(r.atS) || r.atS < 0.0 || r.atS >= durationS)
      bad("dc_field.reversal.at_s", "must lie inside the scenario",
          "write at_s between 0 and duration_s");
    if (!finite(r.durationS) || r.durationS <= 0.0)
      bad("dc_field.reversal.duration_s", "must be > 0", "write duration_s: 0.5");
    if (!finite(r.afterScale) || r.afterScale < 0.0 || r.afterScale > 100.0)
      bad("dc_field.reversal.after_scale", "must be 0..100", "write after_scale: 1");
  }
  for (std::size_t i = 0; i < dcField.ramps.size(); ++i) {
    const RampSpec& r = dcField.ramps[i];
    const std::string f = at("dc_field.ramps", i);
    if (!finite(r.atS) || r.atS < 0.0 || r.atS >= durationS)
      bad(f + ".at_s", "must lie inside the scenario", "write at_s between 0 and duration_s");
    if (!finite(r.durationS) || r.durationS <= 0.0 || r.durationS > durationS)
      bad(f + ".duration_s", "must be > 0 and at most the scenario's duration",
          "write duration_s: 40");
    if (!r.changeGseNt.allFinite() || r.changeGseNt.norm() > 65000.0)
      bad(f + ".change_gse_nt", "must be finite, |change| <= 65000 nT",
          "write change_gse_nt { x: 0 y: 800 z: 0 }");
  }

  double maxOversampledHz = 0.0;
  for (core::BitRate r : rates)
    maxOversampledHz =
        std::max(maxOversampledHz,
                 static_cast<double>(core::sampleRateHz(r) * instrument.oversamplingAt(r)));
  const double fLimit = 0.45 * maxOversampledHz;
  for (std::size_t i = 0; i < waves.size(); ++i) {
    const WaveSpec& w = waves[i];
    const std::string p = at("waves", i) + ".";
    if (!finite(w.frequencyHz) || w.frequencyHz <= 0.0 || w.frequencyHz >= fLimit)
      bad(p + "frequency_hz",
          "must be > 0 and below 0.45 x the highest oversampled rate (" + std::to_string(fLimit) +
              " Hz)",
          "write a lower frequency or raise instrument.oversampling");
    if (!finite(w.amplitudeNt) || w.amplitudeNt < 0.0 || w.amplitudeNt > 65000.0)
      bad(p + "amplitude_nt", "must be 0..65000 nT", "write amplitude_nt: 2");
    if (!finite(w.thetaKbDeg) || w.thetaKbDeg < 0.0 || w.thetaKbDeg > 180.0)
      bad(p + "theta_kb_deg", "must be 0..180", "write theta_kb_deg: 20");
    if (!finite(w.phiDeg) || !finite(w.oscillationAngleDeg) || !finite(w.phaseDeg))
      bad(p + "phase_deg", "angles must be finite", "write degrees");
    const double stop = w.stopS > 0.0 ? w.stopS : durationS;
    if (!finite(w.startS) || !finite(w.stopS) || w.startS < 0.0 || w.stopS < 0.0 ||
        stop <= w.startS)
      bad(p + "stop_s", "the wave must have start_s < stop_s (stop_s 0 = the end)",
          "write start_s: 0 stop_s: 0");
    if (!finite(w.rampS) || w.rampS < 0.0 || 2.0 * w.rampS > stop - w.startS)
      bad(p + "ramp_s", "two ramps must fit between start_s and stop_s", "write a shorter ramp_s");
  }

  const TurbulenceSpec& t = turbulence;
  if (!finite(t.levelAt1HzNt2PerHz) || t.levelAt1HzNt2PerHz < 0.0 || t.levelAt1HzNt2PerHz > 1e4)
    bad("turbulence.level_at_1hz_nt2_per_hz", "must be 0..1e4 nT^2/Hz",
        "write level_at_1hz_nt2_per_hz: 1e-3");
  if (t.levelAt1HzNt2PerHz > 0.0) {
    if (!finite(t.index) || t.index < 0.0 || t.index > 5.0)
      bad("turbulence.index", "must be 0..5", "write index: 2.5");
    if (!finite(t.fMinHz) || t.fMinHz < 1e-3)
      bad("turbulence.f_min_hz", "must be >= 0.001 Hz", "write f_min_hz: 0.1");
    const double fMax = t.fMaxHz > 0.0 ? t.fMaxHz : fLimit;
    if (!finite(t.fMaxHz) || fMax <= t.fMinHz || fMax > fLimit)
      bad("turbulence.f_max_hz", "must lie above f_min_hz and at most 0.45 x the oversampled rate",
          "write f_max_hz: 0 (the default)");
    if (t.tonesPerDecade < 4 || t.tonesPerDecade > 1000)
      bad("turbulence.tones_per_decade", "must be 4..1000", "write tones_per_decade: 40");
  }

  const SensorNoiseSpec& n = sensorNoise;
  if (!finite(n.scale) || n.scale < 0.0 || n.scale > 1e4)
    bad("sensor_noise.scale", "must be 0..1e4", "write scale: 1");
  if (!finite(n.floorNtPerSqrtHz) || n.floorNtPerSqrtHz <= 0.0)
    bad("sensor_noise.floor_nt_per_sqrt_hz", "must be > 0", "write floor_nt_per_sqrt_hz: 3e-5");
  if (!finite(n.kneeHz) || n.kneeHz < 0.0)
    bad("sensor_noise.knee_hz", "must be >= 0", "write knee_hz: 10");

  const TelemetrySpec& m = telemetry;
  if (!finite(m.packetLossProbability) || m.packetLossProbability < 0.0 ||
      m.packetLossProbability > 0.5)
    bad("telemetry.packet_loss_probability", "must be 0..0.5",
        "write packet_loss_probability: 0.001");
  if (m.compression == telemetry::Compression::kCoarseDelta12 &&
      (m.coarseShift < 1 || m.coarseShift > 4))
    bad("telemetry.coarse_shift", "must be 1..4 for COARSE_DELTA12 (ICD 4)",
        "write coarse_shift: 2");
  if (m.samplesPerPacket < 0 || m.samplesPerPacket > telemetry::kMaxSamplesPerPacket)
    bad("telemetry.samples_per_packet", "must be 1..4096 (0 = one second)",
        "write samples_per_packet: 0");

  if (instrument.oversampling < 0 || instrument.oversampling > 64)
    bad("instrument.oversampling", "must be 1..64 (0 = the default)", "write oversampling: 8");

  if (fgm.enabled) {
    if (fgm.periodUs < 1 || fgm.periodUs > 4'000'000)
      bad("fgm.period_us", "must be 1..4000000 microseconds (ICD 10: > 0; 4 s is spin resolution)",
          "write period_us: 44643 (22.4 Hz)");
    if (fgm.vectorsPerPacket < 0 || fgm.vectorsPerPacket > telemetry::kMaxFgmVectorsPerPacket)
      bad("fgm.vectors_per_packet", "must be 1..2048 (ICD 10; 0 = about one second)",
          "write vectors_per_packet: 0");
    if (!fgm.noiseRmsNt.allFinite() || (fgm.noiseRmsNt.array() < 0.0).any())
      bad("fgm.noise_rms_nt", "must be finite and >= 0 per axis",
          "write noise_rms_nt { x: 0.01 y: 0.01 z: 0.01 }");
    if (!fgm.offsetNt.allFinite() || (fgm.offsetNt.array().abs() > 1e4).any())
      bad("fgm.offset_nt", "must be finite, at most 1e4 nT per axis",
          "write offset_nt { x: 0 y: 0 z: 0 }");
    if (!fgm.gainError.allFinite() || (fgm.gainError.array() <= -1.0).any() ||
        (fgm.gainError.array() > 10.0).any())
      bad("fgm.gain_error", "must be above -1 and at most 10 per axis (relative)",
          "write gain_error { x: 0.015 y: 0.015 z: 0.015 }");
    if (!fgm.timingErrorS.allFinite() || (fgm.timingErrorS.array().abs() > 1.0).any())
      bad("fgm.timing_error_s", "must be finite, at most 1 s per axis",
          "write timing_error_s { x: 0 y: 0 z: 0 }");
    if (!finite(fgm.spinPhaseErrorDeg) || std::abs(fgm.spinPhaseErrorDeg) > 180.0)
      bad("fgm.spin_phase_error_deg", "must be -180..180", "write spin_phase_error_deg: 2");
  }
}

int FgmSpec::vectorsPerPacketValue() const {
  if (vectorsPerPacket > 0) return vectorsPerPacket;
  const long n = std::lround(1e6 / static_cast<double>(std::max<std::uint32_t>(periodUs, 1)));
  return static_cast<int>(std::clamp<long>(n, 1, telemetry::kMaxFgmVectorsPerPacket));
}

}  // namespace staff::simulation
