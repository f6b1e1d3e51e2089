// The science monitors of one spacecraft in staffd (issue 18; docs/science-monitors.md): a
// monitors::MonitorStage fed from the spacecraft worker's own front-end items (attitude, FGM) and
// pipeline outputs, its results mapped to the xcal / waves / noise topics (MonitorMessages) and the
// monitor metrics (MonitorMetrics). The worker calls push() with each item before the pipeline
// takes it, process() with each pipeline output it maps, seek() at a replay seek, flush() at the
// end. Not thread-safe: it lives on the spacecraft's worker thread, like the pipeline and the
// MessageBuilder.
#pragma once

#include <memory>
#include <vector>

#include "config/MonitorsConfig.hpp"
#include "daemon/MessageBuilder.hpp"
#include "daemon/MonitorMessages.hpp"
#include "daemon/MonitorMetrics.hpp"
#include "monitors/MonitorStage.hpp"

namespace staff::transport {

class SpacecraftMonitors {
 public:
  // metrics may be null (no metrics). Throws core::ConfigError when the sensitivity file fails.
  SpacecraftMonitors(int spacecraft, const MonitorsConfig& config, HeaderContext context,
                     TopicSequencer& sequencer, MonitorMetrics* metrics);

  bool enabled() const { return enabled_; }
  void push(const telemetry::FrontEndItem& item, const pipeline::SpacecraftPipeline& pipeline);
  void process(const pipeline::PipelineOutput& out, const pipeline::SpacecraftPipeline& pipeline,
               std::vector<OutgoingMessage>& messages);
  void flush(std::vector<OutgoingMessage>& messages);
  // A replay seek, after the pipeline's seek output went through process() (MonitorStage::seek):
  // what waited is published with the data before the jump, the stream state starts afresh.
  void seek(std::vector<OutgoingMessage>& messages);
  // Times the cross-calibration statistics restarted after a seek back (0 without monitors).
  std::uint64_t statisticsRestarts() const {
    return stage_ ? stage_->xcal().statisticsRestarts() : 0;
  }
  void setSequencer(TopicSequencer& sequencer) { messages_.setSequencer(sequencer); }
  const monitors::MonitorStage* stage() const { return stage_.get(); }

 private:
  void publish(std::vector<OutgoingMessage>& messages);

  int sc_;
  bool enabled_;
  std::unique_ptr<monitors::MonitorStage> stage_;  // null when every monitor is off
  MonitorMessages messages_;
  MonitorMetrics* metrics_;
  monitors::MonitorStageOutput result_;  // scratch
};

}  // namespace staff::transport
