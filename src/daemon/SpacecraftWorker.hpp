// One spacecraft's worker: its queue -> its SpacecraftPipeline -> MessageBuilder -> the publisher,
// with the restart re-prime (JournalReprime) and the per-spacecraft metrics and counters.
#pragma once

#include <chrono>
#include <cstdint>
#include <latch>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "daemon/DaemonContext.hpp"
#include "daemon/DaemonQueues.hpp"
#include "daemon/JournalReprime.hpp"
#include "daemon/MessageBuilder.hpp"
#include "daemon/SpacecraftMonitors.hpp"
#include "pipeline/SpacecraftPipeline.hpp"

namespace staff::transport {

// Stores the spacecraft's channel (its input queue and counters), its pipeline and message
// builder (built on the worker thread: kernel design and FFTW planning take seconds, in parallel
// for the spacecraft), the re-prime state and the output being mapped (po_, msgs_).
// Latency: live, each packet's complete windows are output when it is processed (kLow, or full
// FFT blocks while packets wait behind it); replay, full FFT blocks (RunMode).
// Threads: threadMain() is the worker thread and the only user of everything but channel(),
// which the decode thread (pushes, counters) and the status thread (counters, sizes) share.
//
// Where a per-spacecraft stage hooks in: the worker owns its pipeline and its outputs. What the
// pipeline produced for an item is in po_ (pipeline::PipelineOutput) when emit() runs, and the
// messages mapped from it in msgs_; a stage that derives more from the calibrated output (monitor
// topics, science metrics) is a member of this class fed in emit() before po_ is cleared, and
// appends its messages to msgs_ (they are then published with the others, re-prime included).
class SpacecraftWorker {
 public:
  SpacecraftWorker(DaemonContext& ctx, pipeline::PipelineConfig config, std::size_t queueItems);
  ~SpacecraftWorker();
  SpacecraftWorker(const SpacecraftWorker&) = delete;
  SpacecraftWorker& operator=(const SpacecraftWorker&) = delete;

  int spacecraft() const { return channel_.sc; }
  SpacecraftChannel& channel() { return channel_; }

  // The worker thread's body: builds (and, live, plans) the pipeline and counts `prepared` down,
  // then processes the queue until the decode thread closes it and it is empty, then flushes the
  // pipeline and publishes the rest. An exception is the daemon's failure (DaemonContext::
  // guarded); the queue is then emptied until closed, so that the decode thread never waits for
  // room in it (replay).
  void threadMain(std::latch& prepared);

  // A configuration reload's new calibrations and their (NBR, HBR) ids (any thread): taken before
  // the worker's next item and applied from the spacecraft's next segment start, where the
  // CALIBRATION_CHANGE events go out and staff_calibration_info follows.
  void offerCalibrations(pipeline::RateCalibrations calibrations,
                         std::pair<std::string, std::string> ids);

 private:
  void takeOffer();
  void noteCalibrationChange();
  void run(std::latch& prepared, bool& countedDown);
  void process(WorkItem& item);
  void journalEnd();
  void map(const pipeline::PipelineOutput& out, bool cutBlocks);
  void emit(SteadyClock::time_point arrival);
  void publishMessages(SteadyClock::time_point arrival);
  void observe();
  void logEvent(const pipeline::PipelineEvent& e);

  DaemonContext& ctx_;
  const pipeline::PipelineConfig config_;               // the spacecraft's pipeline settings
  SpacecraftChannel channel_;                           // input queue and shared counters
  std::unique_ptr<pipeline::SpacecraftPipeline> pipe_;  // built on the worker thread
  TopicSequencer scratch_;                              // numbering of re-primed output
  JournalReprime reprime_;                              // restart: what was published already
  std::unique_ptr<MessageBuilder> builder_;             // Protobuf mapping of pipe_'s output
  std::unique_ptr<SpacecraftMonitors> monitors_;        // science monitors on pipe_'s in/output
  std::uint64_t xcalRestartsLogged_ = 0;                // monitors_->statisticsRestarts() logged
  pipeline::PipelineOutput po_;                         // the output of the item being processed
  std::vector<OutgoingMessage> msgs_;                   // messages mapped, not yet published
  SteadyClock::time_point arrival_;                     // arrival of the item being processed
  bool idlePrepare_ = false;           // live: prepare the next block once the queue stays empty
  std::uint64_t preparedCounted_ = 0;  // pipe_->preparedBlocks() already counted in the metric
  bool runStartPending_ = false;       // a new run with a journal: RUN_START still to be sent
  struct Offer {
    pipeline::RateCalibrations calibrations;
    std::pair<std::string, std::string> ids;  // (NBR, HBR) calibration ids
  };
  std::mutex offerMu_;          // guards offer_ (the reloading thread and the worker)
  std::optional<Offer> offer_;  // offerCalibrations, not yet taken by the worker
};

}  // namespace staff::transport
