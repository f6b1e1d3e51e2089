// staffd's status message, systemd notifications, queue and memory metrics (StatusReporter.hpp).
#include "daemon/StatusReporter.hpp"

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>

#include "config/Topics.hpp"
#include "daemon/MessageBuilder.hpp"

namespace staff::transport {
namespace {

double unixNowS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Memory back to the system after a burst (docs/operations.md, "Memory"): glibc keeps freed
// memory in its arenas; once the queues held at least this much and are down to a quarter of it,
// the status thread calls malloc_trim.
constexpr std::size_t kTrimAfterQueueBytes = 4u << 20;

double residentBytes() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0, resident = 0;
  if (!(statm >> pages >> resident)) return 0.0;
  return resident * static_cast<double>(::sysconf(_SC_PAGESIZE));
}

}  // namespace

StatusReporter::StatusReporter(DaemonContext& ctx, IngestStage& ingest,
                               std::map<int, SpacecraftChannel*> channels)
    : ctx_(ctx), ingest_(ingest), channels_(std::move(channels)) {}

void StatusReporter::wake() {
  std::lock_guard lock(mu_);
  cv_.notify_all();
}

void StatusReporter::setInputDone() {
  inputDone_.store(true);
  wake();
}

std::string StatusReporter::statusLine() {
  const telemetry::FrontEndCounters fc = ingest_.frontEndCounters();
  std::uint64_t accepted = 0;
  for (const auto a : fc.accepted) accepted += a;
  std::string line = std::string(ctx_.mode->name()) + ": " + std::to_string(accepted) +
                     " packets, " + std::to_string(fc.rejectedTotal()) + " rejected";
  for (const auto& [sc, ch] : channels_) {
    const ScCounters& c = ch->counters;
    line += "; sc" + std::to_string(sc) + " ";
    const int rate = c.rate.load();
    if (rate < 0) {
      line += "no data";
      continue;
    }
    line += std::string(static_cast<core::BitRate>(rate) == core::BitRate::kHbr ? "HBR" : "NBR") +
            " " + std::to_string(c.decoded.load()) + " decoded " +
            std::to_string(c.published.load()) + " published";
  }
  return line;
}

void StatusReporter::notifyReady() {
  if (!stoppingNotified_.load() && !notifier_.ready(statusLine()))  // not after a stop
    ctx_.log->log(LogLevel::kWarning, "sd_notify",
                  {{"detail", "READY=1 not delivered: " + notifier_.error()}});
}

void StatusReporter::notifyStopping() {
  if (!stoppingNotified_.exchange(true))
    notifier_.stopping("stopping: flushing pipelines, publishing");
}

// Big but flat: one field of the message after the other (docs/topics.md, staff.status).
v1::Status StatusReporter::status() {
  v1::Status s;
  auto* h = s.mutable_header();
  h->set_schema_version(1);
  h->set_mode(ctx_.mode->headerMode());
  h->set_run_id(ctx_.runId);
  h->set_sequence(ctx_.sequencer.next(kStatusTopic));
  h->set_calibration_id(ctx_.calibrations.combinedId);
  h->set_published_unix_ns(static_cast<std::int64_t>(unixNowS() * 1e9));
  s.set_uptime_s(std::chrono::duration<double>(SteadyClock::now() - ctx_.started).count());
  const telemetry::FrontEndCounters fc = ingest_.frontEndCounters();
  const std::uint64_t rawDropped = ingest_.ingestDropped();
  const std::uint64_t unconfigured = ingest_.unconfiguredItems();
  std::uint64_t queueDropped = 0;  // dropped before decoding, so not among fc.packets
  for (const auto& [sc, ch] : channels_) queueDropped += ch->counters.queueDropped.load();
  s.set_messages_offered(fc.packets + rawDropped + queueDropped);
  s.set_packets_rejected(fc.rejectedTotal());
  auto& byReason = *s.mutable_rejected_by_reason();
  for (std::size_t r = 0; r < telemetry::kRejectReasonCount; ++r)
    byReason[std::string(telemetry::rejectReasonName(static_cast<telemetry::RejectReason>(r)))] =
        fc.rejected[r];
  if (rawDropped > 0) byReason["ingest_queue_full"] = rawDropped;
  if (queueDropped > 0) byReason["pipeline_queue_full"] = queueDropped;
  if (unconfigured > 0) byReason["unconfigured_spacecraft"] = unconfigured;
  for (const auto& [sc, ch] : channels_) {
    const ScCounters& c = ch->counters;
    auto* x = s.add_spacecraft();
    x->set_spacecraft(static_cast<std::uint32_t>(sc));
    const int rate = c.rate.load();
    x->set_rate(rate < 0 ? v1::RATE_UNSPECIFIED : toProto(static_cast<core::BitRate>(rate)));
    x->set_samples_decoded(c.decoded.load());
    x->set_samples_published(c.published.load());
    x->set_segments(c.segments.load());
    x->set_missing_samples(c.missing.load());
    x->set_spin_period_s(c.spinPeriod.load());
    x->set_b_perp_nt(c.bPerp.load());
    x->set_last_packet_tt2000_ns(c.lastPacketTt2000.load());
    x->set_queue_depth(ch->queue.size());
    x->set_time_steps(c.timeSteps.load());
  }
  for (const auto& [topic, n] : ctx_.publisher->droppedByTopic())
    (*s.mutable_publish_dropped_by_topic())[topic] = n;
  s.set_input_done(inputDone_.load());
  s.set_version(ctx_.version);
  return s;
}

v1::Status StatusReporter::publishStatus(bool tagged) {
  std::string payload;
  const v1::Status s = status();
  s.SerializeToString(&payload);
  const PublishTag tag = tagged ? PublishTag{true, 0, 0, s.header().sequence()} : PublishTag{};
  ctx_.publish(std::string(kStatusTopic), std::move(payload), tag);
  return s;
}

void StatusReporter::threadMain() {
  const auto interval = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(ctx_.config.output.statusIntervalS));
  // systemd's watchdog (WatchdogSec=): WATCHDOG=1 every half period from this loop, between the
  // status messages when the period is shorter than output.status_interval_s.
  const auto ping = std::chrono::duration_cast<SteadyClock::duration>(notifier_.watchdogInterval());
  auto nextStatus = SteadyClock::now() + interval;
  auto nextPing = ping.count() > 0 ? SteadyClock::now() : SteadyClock::time_point::max();
  std::unique_lock lock(mu_);
  while (!ctx_.stopping() && !inputDone_.load()) {
    cv_.wait_until(lock, std::min(nextStatus, nextPing));
    if (ctx_.stopping() || inputDone_.load()) break;
    const auto now = SteadyClock::now();
    if (now >= nextPing) {
      notifier_.watchdog();
      nextPing = now + ping;
    }
    if (now < nextStatus) continue;
    nextStatus = now + interval;
    ctx_.checkJournal();
    ctx_.checkPublisher();
    publishStatus(true);
    notifier_.status(statusLine());
    watchMemory();
    logPublishDrops();
  }
}

void StatusReporter::logPublishDrops() {
  for (const auto& [topic, n] : ctx_.publisher->droppedByTopic()) {
    auto& seen = dropsLogged_[topic];
    if (n <= seen) continue;
    ctx_.log->log(LogLevel::kWarning, "publish_dropped",
                  {{"topic", topic},
                   {"new", n - seen},
                   {"total", n},
                   {"detail", "a subscriber's queue was full (a lower bound, docs/topics.md)"}});
    seen = n;
  }
}

// Every status interval: the queues' octets and the resident set to the metrics; after a burst
// (the queues held kTrimAfterQueueBytes or more and hold a quarter of that or less now) the freed
// memory goes back to the system. glibc keeps what a thread freed in that thread's arena and
// returns only the top of a heap by itself: after a 6 s flood of valid HBR packets RSS was 72 MiB
// without this, 49 MiB with it (peak 102-115 MiB, baseline 29 MiB; one run each,
// docs/reliability.md "Adversarial test").
void StatusReporter::watchMemory() {
  BoundedQueue<RawPacket>& raw = ingest_.rawQueue();
  std::size_t now = raw.bytes(), peak = raw.takePeakBytes();
  ctx_.metrics->queueBytes("ingest", 0, static_cast<double>(raw.bytes()));
  for (auto& [sc, ch] : channels_) {
    const std::size_t b = ch->queue.bytes();
    now += b;
    peak += ch->queue.takePeakBytes();
    ctx_.metrics->queueBytes("pipeline", sc, static_cast<double>(b));
  }
  const std::size_t pub = ctx_.publisher->queueBytes();
  now += pub;
  peak += pub;
  ctx_.metrics->queueBytes("publish", 0, static_cast<double>(pub));
  trimPeakBytes_ = std::max(trimPeakBytes_, peak);
  if (trimPeakBytes_ >= kTrimAfterQueueBytes && now <= trimPeakBytes_ / 4) {
#ifdef __GLIBC__
    ::malloc_trim(0);
#endif
    trimPeakBytes_ = 0;
  }
  ctx_.metrics->residentMemory(residentBytes());
}

}  // namespace staff::transport
