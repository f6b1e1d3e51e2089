// One spacecraft's worker thread (SpacecraftWorker.hpp).
#include "daemon/SpacecraftWorker.hpp"

#include <algorithm>
#include <cmath>

#include "journal/ReplayController.hpp"
#include "staff/v1/messages.pb.h"

namespace staff::transport {
namespace {

// Pipeline output handed to the message builder at a time (SpacecraftPipeline::setOutputChunk).
constexpr std::size_t kOutputChunkSamples = 2048;
// Live: how long a worker's queue stays empty before it prepares the next packet's block. Longer
// than a burst of the spacecraft's packets of one second (p99 under 4 ms with four spacecraft on
// two cores, docs/performance.md), far shorter than the one-second packets of the simulated
// streams.
constexpr auto kIdlePrepareDelay = std::chrono::milliseconds(20);

// header.sequence of a message already serialised, replaced (re-prime: the scratch numbering of
// the replayed output is replaced by the run's own, docs/journal.md).
template <class M>
void restampAs(OutgoingMessage& m, std::uint64_t sequence) {
  M msg;
  if (!msg.ParseFromString(m.payload)) return;
  msg.mutable_header()->set_sequence(sequence);
  m.payload.clear();
  msg.SerializeToString(&m.payload);
  m.sequence = sequence;
}

void restamp(OutgoingMessage& m, std::uint64_t sequence) {
  if (m.topic.ends_with(".wf.sr2") || m.topic.ends_with(".wf.gse"))
    restampAs<v1::WaveformBlock>(m, sequence);
  else if (m.topic.ends_with(".dc.sr2"))
    restampAs<v1::DcField>(m, sequence);
  else if (m.topic.ends_with(".spectra.sr2"))
    restampAs<v1::Spectrum>(m, sequence);
  else if (m.topic.ends_with(".event"))
    restampAs<v1::Event>(m, sequence);
  else
    MonitorMessages::restamp(m, sequence);  // xcal, waves, noise
}

std::uint64_t reprimeTarget(const DaemonContext& ctx, int sc) {
  const auto& until = ctx.journalStart.reprimeUntil;
  const auto it = until.find(sc);
  return it == until.end() ? 0 : it->second;
}

}  // namespace

SpacecraftWorker::SpacecraftWorker(DaemonContext& ctx, pipeline::PipelineConfig config,
                                   std::size_t queueItems)
    : ctx_(ctx),
      config_(std::move(config)),
      channel_(config_.spacecraft, queueItems,
               static_cast<std::size_t>(ctx.config.queueBytesPerSpacecraft)),
      reprime_(reprimeTarget(ctx, config_.spacecraft)) {}

SpacecraftWorker::~SpacecraftWorker() = default;

void SpacecraftWorker::threadMain(std::latch& prepared) {
  bool countedDown = false;
  ctx_.guarded("worker", spacecraft(), [&] { run(prepared, countedDown); });
  if (!countedDown) prepared.count_down();
  while (!channel_.queue.closedAndEmpty()) channel_.queue.pop(std::chrono::milliseconds(100));
}

void SpacecraftWorker::run(std::latch& prepared, bool& countedDown) {
  const int sc = spacecraft();
  const RunMode& mode = *ctx_.mode;
  pipeline::PipelineConfig pc = config_;
  pc.deconvolver.latency = mode.startLatency();
  pipe_ = std::make_unique<pipeline::SpacecraftPipeline>(pc, ctx_.calibrations.bySpacecraft.at(sc));
  // Live: FFTW planning before the daemon is ready, not at the first packet.
  if (mode.planAtStart()) pipe_->prepare();
  prepared.count_down();
  countedDown = true;
  const auto& ids = ctx_.calibrations.ids.at(sc);
  HeaderContext header{ctx_.runId, mode.headerMode(), ids.first, ids.second};
  builder_ = std::make_unique<MessageBuilder>(sc, ctx_.config.output, header,
                                              reprime_.priming() ? scratch_ : ctx_.sequencer);
  monitors_ = std::make_unique<SpacecraftMonitors>(sc, ctx_.config.monitors, header,
                                                   reprime_.priming() ? scratch_ : ctx_.sequencer,
                                                   ctx_.monitorMetrics.get());
  // A full FFT block is mapped and published in pieces of kOutputChunkSamples (blocks of the
  // waveform topics stay open across pieces, so the messages are the same).
  arrival_ = SteadyClock::now();
  pipe_->setOutputChunk(kOutputChunkSamples, [this](pipeline::PipelineOutput& out) {
    map(out, false);
    emit(arrival_);
    out.clear();
  });
  // A new run with a journal: RUN_START says why it is new, ahead of the run's first data (a
  // subscriber connected by then receives it).
  runStartPending_ = ctx_.journal && !ctx_.journalStart.recovering;
  BoundedQueue<WorkItem>& q = channel_.queue;
  for (;;) {
    auto item = q.pop(idlePrepare_ ? kIdlePrepareDelay : std::chrono::milliseconds(200));
    ctx_.metrics->queueDepth(sc, static_cast<double>(q.size()));
    if (!item) {
      if (q.closedAndEmpty()) break;
      // Live: once the queue has been empty for kIdlePrepareDelay (the other spacecraft's
      // packets of the same second are through), the part of the next packet's deconvolver
      // block that the samples already received determine is computed
      // (SpacecraftPipeline::prepareNextBlock), which leaves about half the work for the
      // packet's arrival (docs/performance.md, "Latency").
      if (idlePrepare_) {
        pipe_->prepareNextBlock();
        idlePrepare_ = false;
      }
      continue;
    }
    idlePrepare_ = mode.prepareWhileIdle();
    // Replay control: while paused the item waits here, before anything of it is calibrated.
    ReplayController* hold = mode.replayControl();
    if (hold) hold->enterOutput();
    struct Leave {
      ReplayController* c;
      ~Leave() {
        if (c) c->leaveOutput();
      }
    } leave{hold};
    if (ctx_.beforeWorkItem) ctx_.beforeWorkItem(sc);
    process(*item);
  }
  arrival_ = SteadyClock::now();
  pipe_->flush(po_);
  map(po_, true);
  builder_->finish(msgs_);
  monitors_->flush(msgs_);
  emit(SteadyClock::now());
}

void SpacecraftWorker::offerCalibrations(pipeline::RateCalibrations calibrations,
                                         std::pair<std::string, std::string> ids) {
  std::lock_guard lock(offerMu_);
  offer_.emplace(Offer{std::move(calibrations), std::move(ids)});
}

// A reload's offer goes to the pipeline and the builder together: both switch at the next
// segment start (SpacecraftPipeline::setCalibrations, MessageBuilder::setNextCalibrationIds).
void SpacecraftWorker::takeOffer() {
  std::optional<Offer> offer;
  {
    std::lock_guard lock(offerMu_);
    offer.swap(offer_);
  }
  if (!offer) return;
  pipe_->setCalibrations(std::move(offer->calibrations));
  builder_->setNextCalibrationIds(offer->ids.first, offer->ids.second);
}

// After a segment start that applied a reload's ids: the metric and the log follow.
void SpacecraftWorker::noteCalibrationChange() {
  const auto previous = builder_->takeAppliedCalibration();
  if (!previous) return;
  const HeaderContext& now = builder_->context();
  ctx_.metrics->calibrationInfo(spacecraft(), "nbr", now.calibrationIdNbr);
  ctx_.metrics->calibrationInfo(spacecraft(), "hbr", now.calibrationIdHbr);
  ctx_.log->log(LogLevel::kInfo, "calibration_change",
                {{"sc", spacecraft()},
                 {"nbr", previous->first + " -> " + now.calibrationIdNbr},
                 {"hbr", previous->second + " -> " + now.calibrationIdHbr},
                 {"detail", "the reloaded calibration applies from this segment on"}});
}

// One item of the queue: through the pipeline and the builder, then published.
void SpacecraftWorker::process(WorkItem& item) {
  takeOffer();
  if (std::holds_alternative<JournalEnd>(item.what)) {
    journalEnd();
    return;
  }
  const RunMode& mode = *ctx_.mode;
  arrival_ = item.arrival;
  if (runStartPending_) {
    builder_->runStart(ctx_.journalStart.newRunReason, msgs_);
    runStartPending_ = false;
  }
  // Live: while packets wait behind this one (a burst, a catch-up after a stall), windows are
  // deferred to full FFT blocks, about 30 times cheaper per sample at CAA HBR than the
  // few-window blocks of kLow; with the queue empty every complete window is output at once.
  // Outputs do not depend on it (up to the direct/FFT rounding the equivalence tests allow), but
  // the waveform block boundaries do: with a journal, whose restart re-prime counts the messages
  // already published (docs/journal.md), the pipeline stays in kLow so that they are repeatable.
  if (mode.adaptLatencyToBacklog(ctx_.journal != nullptr))
    pipe_->setLatency(channel_.queue.size() > 0 ? calibration::DeconvolverLatency::kThroughput
                                                : calibration::DeconvolverLatency::kLow,
                      po_);
  const bool cut = mode.cutBlocksPerItem();
  if (const auto* fe = std::get_if<telemetry::FrontEndItem>(&item.what)) {
    monitors_->push(*fe, *pipe_);  // attitude and FGM packets, with the frames state before it
    pipe_->push(*fe, po_);
    map(po_, cut);
  } else if (std::holds_alternative<IdleFlush>(item.what)) {
    pipe_->closeSegment(po_);  // the last samples with EDGE, SEGMENT_END: as at a gap
    map(po_, true);
  } else if (std::holds_alternative<Seek>(item.what)) {
    pipe_->seek(po_);  // replay control: as at a gap, and the spin model and attitude afresh
    map(po_, true);
    monitors_->seek(msgs_);  // what waited, with the data before the jump; then afresh
  } else if (const auto* r = std::get_if<RejectionNotice>(&item.what)) {
    map(po_, cut);
    builder_->rejection(r->reason, r->apid, r->count, msgs_);
  }
  emit(item.arrival);
  noteCalibrationChange();
  if (const std::uint64_t p = pipe_->preparedBlocks(); p > preparedCounted_) {
    ctx_.metrics->preparedBlocks(spacecraft(), p - preparedCounted_);
    preparedCounted_ = p;
  }
}

// A pipeline output to messages: the builder's topics, then the science monitors' (same order on
// a journal re-run: both are functions of the output alone).
void SpacecraftWorker::map(const pipeline::PipelineOutput& out, bool cutBlocks) {
  builder_->add(out, cutBlocks, msgs_);
  monitors_->process(out, *pipe_, msgs_);
  if (const std::uint64_t n = monitors_->statisticsRestarts(); n != xcalRestartsLogged_) {
    xcalRestartsLogged_ = n;
    ctx_.log->log(LogLevel::kInfo, "xcal_statistics_restart",
                  {{"sc", spacecraft()},
                   {"detail",
                    "a seek back: the cross-calibration statistics start afresh (the estimates "
                    "sought back must not count twice)"}});
  }
}

// The verified journal re-ran to fewer messages than were published: a setting that shapes
// messages changed undetected. Continuing would publish indices twice under this run id, so this
// spacecraft publishes nothing more, the checkpoint is marked, and the daemon stops (exit 1); the
// next start is a new run.
void SpacecraftWorker::journalEnd() {
  const auto why = reprime_.journalEnd(spacecraft());
  if (!why) return;
  ctx_.log->log(
      LogLevel::kError, "journal_reprime_short",
      {{"sc", spacecraft()},
       {"reached", reprime_.position()},
       {"published", reprime_.alreadyPublished()},
       {"detail", "the run cannot be continued exactly: stopping; the next start is a new run"}});
  if (ctx_.journal) ctx_.journal->abandon(*why);
  ctx_.fail(*why + " (docs/journal.md): restart to begin a new run");
}

// What the pipeline produced (po_) and the builder mapped (msgs_) goes out: events logged and
// counted, messages published (through the re-prime), observations to the counters and metrics.
void SpacecraftWorker::emit(SteadyClock::time_point arrival) {
  if (reprime_.state() == JournalReprime::State::kAbandoned) {
    msgs_.clear();
    po_.clear();
    return;
  }
  for (const auto& e : po_.events) logEvent(e);
  for (const auto& e : po_.events) {
    if (e.kind != pipeline::EventKind::kSegmentStart) continue;
    channel_.counters.segments.fetch_add(1);
    if (e.start && e.start->missingSamples)
      channel_.counters.missing.fetch_add(
          static_cast<std::uint64_t>(std::max<std::int64_t>(0, *e.start->missingSamples)));
  }
  publishMessages(arrival);
  po_.clear();
  if (reprime_.caughtUp()) {
    builder_->setSequencer(ctx_.sequencer);
    monitors_->setSequencer(ctx_.sequencer);
    ctx_.log->log(
        LogLevel::kInfo, "journal_reprimed",
        {{"sc", spacecraft()},
         {"suppressed", reprime_.suppressed()},
         {"detail", "re-primed from the journal; messages already published were suppressed"}});
  }
  observe();
}

void SpacecraftWorker::publishMessages(SteadyClock::time_point arrival) {
  const int sc = spacecraft();
  for (auto& m : msgs_) {
    switch (reprime_.next(m)) {
      case JournalReprime::Verdict::kSuppress:
      case JournalReprime::Verdict::kDrop:
        continue;
      case JournalReprime::Verdict::kRestamp:
        restamp(m, ctx_.sequencer.next(m.topic));
        break;
      case JournalReprime::Verdict::kPublish:
        break;
    }
    const PublishTag tag{true, m.deterministic ? sc : 0, reprime_.position(), m.sequence};
    const std::uint64_t n = m.samples;
    const std::string frame = m.frame;
    if (ctx_.publish(std::move(m.topic), std::move(m.payload), tag) && n > 0) {
      ctx_.metrics->samplesPublished(sc, frame, n);
      if (frame == "sr2") {
        channel_.counters.published.fetch_add(n);
        ctx_.metrics->processingLatency(
            std::chrono::duration<double>(SteadyClock::now() - arrival).count());
      }
    }
  }
  msgs_.clear();
}

// The builder's last spin period and DC field, and the pipeline's rate, to the status counters
// and the metrics.
void SpacecraftWorker::observe() {
  const int sc = spacecraft();
  if (std::isfinite(builder_->lastSpinPeriodS())) {
    channel_.counters.spinPeriod.store(builder_->lastSpinPeriodS());
    ctx_.metrics->spinPeriod(sc, builder_->lastSpinPeriodS());
  }
  if (std::isfinite(builder_->lastBPerpNt())) {
    channel_.counters.bPerp.store(builder_->lastBPerpNt());
    ctx_.metrics->dcBPerp(sc, builder_->lastBPerpNt());
  }
  if (pipe_->currentRate()) channel_.counters.rate.store(static_cast<int>(*pipe_->currentRate()));
}

// Segment starts with a cause other than the first packet, mode changes, attitude updates and
// sun-pulse verdicts: what an operator wants in the journal (the event topic has them all).
void SpacecraftWorker::logEvent(const pipeline::PipelineEvent& e) {
  const int sc = spacecraft();
  Logger& log = *ctx_.log;
  switch (e.kind) {
    case pipeline::EventKind::kSegmentStart: {
      Logger::Fields f{{"sc", sc},
                       {"segment", e.segment},
                       {"reason", e.reason},
                       {"rate", std::string(core::bitRateName(e.rate))},
                       {"first_sample_index", e.firstSampleIndex}};
      if (e.start && e.start->missingSamples)
        f.emplace_back("missing_samples", *e.start->missingSamples);
      // Expected starts are info: the first, one after an idle flush (a new pass or a resumed
      // feed), one after a replay seek (asked for), a rate change that continues the timeline (a
      // planned NBR/HBR switch). A gap, a jump or a rate change with samples missing is a warning.
      const bool planned =
          e.reason == "first" || e.reason == "after_idle_flush" || e.reason == "seek" ||
          (e.reason == "rate_change" && e.start && e.start->missingSamples.value_or(1) == 0);
      log.log(planned ? LogLevel::kInfo : LogLevel::kWarning, "segment_start", f);
      break;
    }
    case pipeline::EventKind::kModeChange:
      log.log(LogLevel::kInfo, "mode_change",
              {{"sc", sc},
               {"from", std::string(core::bitRateName(e.previousRate))},
               {"to", std::string(core::bitRateName(e.rate))}});
      break;
    case pipeline::EventKind::kSegmentEnd:
      log.log(LogLevel::kDebug, "segment_end",
              {{"sc", sc}, {"segment", e.segment}, {"samples", e.samples}});
      break;
    default:
      log.log(LogLevel::kDebug, "pipeline_event",
              {{"sc", sc}, {"kind", static_cast<int>(e.kind)}, {"reason", e.reason}});
      break;
  }
}

}  // namespace staff::transport
