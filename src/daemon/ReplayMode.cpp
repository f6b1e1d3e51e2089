// staffd --replay (ReplayMode.hpp).
#include "daemon/ReplayMode.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "journal/FileReplaySource.hpp"

namespace staff::transport {
namespace {

// Queue bounds in replay mode: raw packets between the reader and the decoder, and decoded items
// per spacecraft (an HBR FFT block is about 27 one-second packets).
constexpr std::size_t kReplayRawQueuePackets = 512;
constexpr std::size_t kReplayWorkQueueItems = 64;
// Replay's bound on the publisher queue and on each subscriber's ZeroMQ queue, in messages.
constexpr int kReplayQueueMessages = 256;
// A progress line (packets, skipped octets) at most this often.
constexpr auto kReplayProgressEvery = std::chrono::seconds(2);

}  // namespace

ReplayMode::ReplayMode(std::string file, ReplayOptions options,
                       telemetry::RawInputPolicy inputPolicy)
    : file_(std::move(file)), options_(std::move(options)), inputPolicy_(inputPolicy) {}

ReplayMode::~ReplayMode() = default;

void ReplayMode::openSources(const DaemonConfig& config, Metrics& metrics, Logger& log) {
  (void)config;
  (void)metrics;
  // Progress goes to the log as the file is read, skipped octets included (an endless input that
  // holds no packet shows as skipped_bytes growing; docs/operations.md).
  ReplayOptions ro = options_;
  ro.progressInterval = kReplayProgressEvery;
  Logger* logger = &log;
  auto src = std::make_unique<FileReplaySource>(file_, ro, [logger](const ReplayProgress& p) {
    Logger::Fields f{{"packets", p.packets}, {"skipped_bytes", p.skippedBytes}};
    if (p.fileSize > 0) {
      char pct[16];
      std::snprintf(pct, sizeof pct, "%.1f", 100.0 * p.fraction());
      f.emplace_back("percent", pct);
    }
    f.emplace_back("finished", p.finished ? "1" : "0");
    logger->log(p.skippedBytes > 0 ? LogLevel::kWarning : LogLevel::kInfo, "replay_progress", f);
  });
  source_ = src.get();
  sources_.push_back(std::move(src));
  inputEndpoints_.push_back("file:" + file_);
}

void ReplayMode::boundQueues(QueueBounds& bounds) const {
  bounds.rawPackets = kReplayRawQueuePackets;
  bounds.workItems = std::min(kReplayWorkQueueItems, bounds.workItems);
}

// Since a full subscriber is waited for, a deep per-subscriber queue only holds memory (HBR
// waveform blocks are ~8 KiB: 10000 of them ~80 MiB): replay caps it at kReplayQueueMessages. So
// is the publisher's own queue: the workers wait for room in it (replay publishes waiting), so a
// deeper one is only read-ahead held in memory (a 70 MiB peak RSS in one of three 4-spacecraft
// HBR replays with output.queue_messages 100000, docs/performance.md "Memory").
void ReplayMode::tunePublisher(PublisherConfig& config) const {
  config.subscriberWait = config.replaySubscriberWait;
  config.sendHighWaterMark = std::min(config.sendHighWaterMark, kReplayQueueMessages);
  config.queueCapacity = std::min<std::size_t>(config.queueCapacity, kReplayQueueMessages);
}

std::optional<std::string> ReplayMode::inputProblem(std::uint64_t validPackets, Logger& log) const {
  if (!source_) return std::nullopt;
  telemetry::RawInputReport r = source_->inputReport();
  r.validPackets = validPackets;
  if (source_->inputError()) r.end = telemetry::RawInputEnd::kInterrupted;
  if (auto problem = telemetry::rawInputProblem(r, inputPolicy_)) {
    log.log(LogLevel::kError, "replay_input_rejected",
            {{"file", file_},
             {"problem", *problem},
             {"bytes_read", r.stats.bytesRead},
             {"skipped_bytes", r.stats.skippedBytes}});
    return file_ + ": " + *problem;
  }
  if (source_->inputError())
    return file_ + ": read error after " + std::to_string(r.stats.bytesRead) + " octets";
  return std::nullopt;
}

void ReplayMode::addStopFields(Logger::Fields& fields) const {
  if (source_) fields.emplace_back("skipped_bytes", source_->readStats().skippedBytes);
}

}  // namespace staff::transport
