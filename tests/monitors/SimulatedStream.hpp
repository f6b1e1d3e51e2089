// Shared by the monitors' stream tests: a `staff sim` scenario through the forward model, the real
// telemetry front end and the spacecraft pipeline (what staffd runs), with the frames state the
// monitors take (the pipeline's spin model and chain, an attitude history fed from the same
// attitude packets), and FGM-like vectors made from the simulation's truth with planted errors.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <random>
#include <variant>
#include <vector>

#include "frames/AttitudeHistory.hpp"
#include "monitors/FgmToSr2.hpp"
#include "monitors/MonitorTypes.hpp"
#include "pipeline/PipelineTestSupport.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "simulation/FieldModel.hpp"
#include "simulation/StreamSimulator.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::monitors::testing {

// Runs `spec` to the end; after every pipeline output, onOutput(output, frames) (the output is then
// cleared). Memory stays bounded by one simulator block, whatever the duration.
inline void runScenario(
    const simulation::ScenarioSpec& spec,
    const std::function<void(const pipeline::PipelineOutput&, const FrameInputs&)>& onOutput) {
  simulation::StreamSimulator sim(spec);
  telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
  pipeline::PipelineConfig pc;
  pc.spacecraft = spec.spacecraft;
  pipeline::SpacecraftPipeline p(pc, pipeline::testing::calibrationsFor(spec.spacecraft));
  frames::AttitudeHistory attitude;
  const FrameInputs frames{attitude, p.spinModel(), p.chain()};
  pipeline::PipelineOutput out;
  std::vector<telemetry::FrontEndItem> items;
  auto feed = [&]() {
    for (const auto& it : items) {
      if (const auto* a = std::get_if<telemetry::AttitudePacket>(&it))
        attitude.add(a->time, a->raDeg, a->decDeg);
      p.push(it, out);
    }
    items.clear();
    if (!out.samples.empty() || !out.events.empty()) onOutput(out, frames);
    out.clear();
  };
  simulation::SimBatch batch;
  while (sim.next(batch)) {
    for (const simulation::SimPacket& pk : batch.packets) {
      if (pk.lost) continue;
      fe.push(pk.bytes, items);
      feed();
    }
    batch.clear();
  }
  fe.flush(items);
  feed();
  p.flush(out);
  if (!out.samples.empty() || !out.events.empty()) onOutput(out, frames);
}

inline Sr2Sample toSr2Sample(const pipeline::CalibratedSample& s) {
  return {s.time, s.bSr2, s.flags};
}

// The DC topic's choice of estimates (MessageBuilder): the first sample at or after each multiple
// of the cadence, when its DC field exists.
class DcPicker {
 public:
  explicit DcPicker(double cadenceS)
      : cadenceNs_(static_cast<std::int64_t>(std::llround(cadenceS * 1e9))) {}
  void add(const pipeline::CalibratedSample& s, std::vector<StaffDcEstimate>& out) {
    if (!have_) {
      next_ = s.time - (s.time % cadenceNs_ + cadenceNs_) % cadenceNs_;
      have_ = true;
    }
    if (s.time < next_) return;
    next_ += cadenceNs_ * ((s.time - next_) / cadenceNs_ + 1);
    if (std::isfinite(s.dcSr2.x()))
      out.push_back({s.time, s.dcSr2.x(), s.dcSr2.y(), s.spinPeriodS, s.flags});
  }

 private:
  std::int64_t cadenceNs_;
  core::Tt2000Ns next_ = 0;
  bool have_ = false;
};

// What an FGM ground chain would deliver for the simulated field, with errors planted on purpose.
struct FgmErrors {
  double gain = 1.0;  // FGM = gain x truth
  double rotationAboutSpinDeg =
      0.0;               // and turned about the spin axis by this (an SR2 azimuth error)
  double timingS = 0.0;  // the vector stamped t holds the field at t - timingS (FGM lags)
  Eigen::Vector3d offsetGseNt = Eigen::Vector3d::Zero();
  double noiseNtPerSqrtHz = 0.01;  // white, per axis (10 pT/sqrt(Hz), a fluxgate's order)
};

// FGM vectors at periodS from the scenario start, from the simulation's FieldModel (the truth the
// simulator used: DC field, waves and turbulence below the FGM Nyquist frequency).
class FgmFromTruth {
 public:
  FgmFromTruth(const simulation::ScenarioSpec& spec, const FgmErrors& errors,
               double periodS = 0.044643)
      : spec_(spec),
        field_(spec, 0.45 / periodS),
        errors_(errors),
        periodS_(periodS),
        periodNs_(static_cast<std::int64_t>(std::llround(periodS * 1e9))),
        rng_(spec.seed * 7919 + 17) {
    attitude_.add(spec.start, spec.attitude.raDeg, spec.attitude.decDeg);
    for (const auto& c : spec.attitude.changes)
      attitude_.add(spec.start + static_cast<core::Tt2000Ns>(std::llround(c.atS * 1e9)), c.raDeg,
                    c.decDeg);
  }
  double periodS() const { return periodS_; }

  // The field itself at t: no error, no noise (the truth the errors are planted on).
  FgmVector truthAt(core::Tt2000Ns t) const {
    const double ts = static_cast<double>(t - spec_.start) * 1e-9;
    Eigen::Vector3d b = field_.dcGse(ts) + field_.wavesGse(ts, 0.45 / periodS_);
    if (spec_.turbulence.levelAt1HzNt2PerHz > 0.0) b += field_.turbulenceGse(ts, 0.45 / periodS_);
    return {t, core::Vec3<core::frame::Gse>(b)};
  }
  // The DC field alone at t (what STAFF's spin-plane DC field estimates).
  FgmVector dcTruthAt(core::Tt2000Ns t) const {
    const double ts = static_cast<double>(t - spec_.start) * 1e-9;
    return {t, core::Vec3<core::frame::Gse>(field_.dcGse(ts))};
  }

  // The vectors with time < until, not yet made (vectors past the scenario's end are not made).
  void makeUntil(core::Tt2000Ns until, std::vector<FgmVector>& out) {
    const core::Tt2000Ns end =
        spec_.start + static_cast<core::Tt2000Ns>(std::llround(spec_.durationS * 1e9));
    std::normal_distribution<double> noise(0.0,
                                           errors_.noiseNtPerSqrtHz * std::sqrt(0.5 / periodS_));
    const double bandLimit = 0.45 / periodS_;
    for (;; ++k_) {
      const core::Tt2000Ns t = spec_.start + k_ * periodNs_;
      if (t >= until || t >= end) break;
      const double ts = static_cast<double>(t - spec_.start) * 1e-9 - errors_.timingS;
      Eigen::Vector3d b = field_.dcGse(ts) + field_.wavesGse(ts, bandLimit);
      if (spec_.turbulence.levelAt1HzNt2PerHz > 0.0) b += field_.turbulenceGse(ts, bandLimit);
      if (errors_.rotationAboutSpinDeg != 0.0) {
        const Eigen::Vector3d axis = attitude_.spinAxisGse(t)->v.normalized();
        b = Eigen::AngleAxisd(-errors_.rotationAboutSpinDeg * std::numbers::pi / 180.0, axis) * b;
      }
      b = errors_.gain * b + errors_.offsetGseNt;
      for (int c = 0; c < 3; ++c) b[c] += noise(rng_);
      out.push_back({t, core::Vec3<core::frame::Gse>(b)});
    }
  }

 private:
  simulation::ScenarioSpec spec_;
  simulation::FieldModel field_;
  FgmErrors errors_;
  double periodS_;
  std::int64_t periodNs_;
  frames::AttitudeHistory attitude_;  // the scenario's attitudes (for the planted rotation only)
  std::int64_t k_ = 0;                // next vector
  std::mt19937_64 rng_;
};

}  // namespace staff::monitors::testing
