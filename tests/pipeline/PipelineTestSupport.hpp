// Shared by the pipeline tests: the model calibrations of a spacecraft and an analytic stream run
// through the real front end and pipeline.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "calibration/TransferFunctionSet.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "pipeline/SpacecraftPipeline.hpp"

namespace staff::pipeline::testing {

inline RateCalibrations calibrationsFor(int sc, const std::string& preset = "caa") {
  calibration::TransferFunctionConfig cfg;
  cfg.directory = std::string(STAFF_SOURCE_DIR) + "/config/transfer-functions";
  const auto set = calibration::TransferFunctionSet::load(cfg, {sc});
  RateCalibrations r;
  r.nbr = std::make_shared<const calibration::Calibration>(
      calibration::CalibrationParams::preset(preset, core::BitRate::kNbr), 25.0,
      set.get(sc, core::BitRate::kNbr));
  r.hbr = std::make_shared<const calibration::Calibration>(
      calibration::CalibrationParams::preset(preset, core::BitRate::kHbr), 450.0,
      set.get(sc, core::BitRate::kHbr));
  return r;
}

struct PipelineRun {
  PipelineOutput out;
  telemetry::FrontEndCounters counters;
  std::size_t expectedSamples = 0;  // samples in the stream's packets
};

// The stream's packets through TelemetryFrontEnd and SpacecraftPipeline, flushed at the end.
inline PipelineRun runPipeline(const StreamSpec& spec, const PipelineConfig& pc,
                               const RateCalibrations* calibrations = nullptr) {
  const frames::FrameChain chain(pc.chain);
  const auto stream = makeStream(spec, chain);
  telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
  SpacecraftPipeline p(pc, calibrations ? *calibrations : calibrationsFor(pc.spacecraft));
  PipelineRun run;
  run.expectedSamples = stream.samples;
  std::vector<telemetry::FrontEndItem> items;
  for (const auto& bytes : stream.packets) {
    items.clear();
    fe.push(bytes, items);
    for (const auto& it : items) p.push(it, run.out);
  }
  items.clear();
  fe.flush(items);
  for (const auto& it : items) p.push(it, run.out);
  p.flush(run.out);
  run.counters = fe.counters();
  return run;
}

}  // namespace staff::pipeline::testing
