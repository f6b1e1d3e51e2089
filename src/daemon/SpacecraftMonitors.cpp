// The science monitors of one spacecraft in staffd.
#include "daemon/SpacecraftMonitors.hpp"

namespace staff::transport {

SpacecraftMonitors::SpacecraftMonitors(int spacecraft, const MonitorsConfig& config,
                                       HeaderContext context, TopicSequencer& sequencer,
                                       MonitorMetrics* metrics)
    : sc_(spacecraft),
      enabled_(config.anyEnabled()),
      messages_(spacecraft, std::move(context), sequencer),
      metrics_(metrics) {
  if (enabled_)
    stage_ = std::make_unique<monitors::MonitorStage>(
        config.stage, config.stage.noiseEnabled ? std::optional(config.curve()) : std::nullopt);
}

void SpacecraftMonitors::push(const telemetry::FrontEndItem& item,
                              const pipeline::SpacecraftPipeline& pipeline) {
  if (stage_) stage_->push(item, pipeline);
}

void SpacecraftMonitors::publish(std::vector<OutgoingMessage>& messages) {
  if (result_.empty()) return;
  messages_.add(result_, *stage_, messages);
  if (metrics_) metrics_->update(sc_, *stage_, result_);
  result_.clear();
}

void SpacecraftMonitors::process(const pipeline::PipelineOutput& out,
                                 const pipeline::SpacecraftPipeline& pipeline,
                                 std::vector<OutgoingMessage>& messages) {
  // Also with an empty output: FGM pushed since may release DC estimates waiting for it.
  if (!stage_) return;
  stage_->process(out, pipeline, result_);
  publish(messages);
}

void SpacecraftMonitors::seek(std::vector<OutgoingMessage>& messages) {
  if (!stage_) return;
  stage_->seek(result_);
  publish(messages);
}

void SpacecraftMonitors::flush(std::vector<OutgoingMessage>& messages) {
  if (!stage_) return;
  stage_->flush(result_);
  publish(messages);
}

}  // namespace staff::transport
