// staffd's ingest: input threads, the raw queue, the decode thread (IngestStage.hpp).
#include "daemon/IngestStage.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include "telemetry/RawFileReader.hpp"

namespace staff::transport {
namespace {

double unixNowS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string apidHex(std::uint16_t apid) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%03X", static_cast<unsigned>(apid));
  return s;
}

}  // namespace

IngestStage::IngestStage(DaemonContext& ctx, std::map<int, SpacecraftChannel*> channels)
    : ctx_(ctx), channels_(std::move(channels)), fe_(ctx.config.apidMap, ctx.config.tracker) {
  QueueBounds bounds;
  ctx_.mode->boundQueues(bounds);
  raw_.setCapacity(bounds.rawPackets);
  raw_.setByteCapacity(static_cast<std::size_t>(ctx_.config.ingestQueueBytes));
}

void IngestStage::rerunJournal() {
  const JournalRecovery& rec = ctx_.journal->recovery();
  std::size_t nextFlush = 0;
  std::uint64_t packets = 0;
  for (const auto& path : rec.segments) {
    std::ifstream in(path, std::ios::binary);
    telemetry::RawFileReader reader(in);
    std::span<const std::uint8_t> p;
    std::uint64_t offset = 0;
    while (!ctx_.stopping() && reader.next(p, offset)) {
      raw_.push(RawPacket{std::vector<std::uint8_t>(p.begin(), p.end()), SteadyClock::now(),
                          Origin::kJournal},
                rawPacketBytes(p.size()));
      ++packets;
      for (; nextFlush < rec.flushAfter.size() && rec.flushAfter[nextFlush] <= packets;
           ++nextFlush) {
        RawPacket mark{{}, SteadyClock::now(), Origin::kFlushMarker};
        mark.idleSpacecraft = rec.flushSpacecraft.at(nextFlush);
        raw_.push(std::move(mark), rawPacketBytes(0));
      }
    }
  }
  raw_.push(RawPacket{{}, SteadyClock::now(), Origin::kJournalEnd});
  ctx_.log->log(LogLevel::kInfo, "journal_rerun",
                {{"run_id", ctx_.runId}, {"packets", packets}, {"segments", rec.segments.size()}});
}

int IngestStage::spacecraftOf(std::uint16_t apid) const {
  const auto e = ctx_.config.apidMap.find(apid);
  return e ? e->spacecraft : 0;
}

void IngestStage::countIngestDrop(std::span<const std::uint8_t> packet) {
  const auto n = rawDropped_.fetch_add(1) + 1;
  ctx_.metrics->packetDropped(DropReason::kIngestQueueFull, spacecraftOf(apidOf(packet)));
  std::uint64_t suppressed = 0;
  if (ctx_.log->rateLimit("ingest_queue_full", DaemonContext::kWarnEvery, suppressed))
    ctx_.log->log(LogLevel::kWarning, "ingest_queue_full",
                  {{"dropped_total", n},
                   {"suppressed", suppressed},
                   {"detail",
                    "decode thread behind: packet dropped (staff_packets_dropped_total, status "
                    "rejected_by_reason)"}});
}

// The packet is looked at where the source received it (no copy): a message whose framing is
// wrong (checkFraming: length, header, length field, CRC) is not copied at all, only its verdict
// is queued for the decode thread to count; a packet that would not fit into the ingest queue's
// octet bound is dropped, counted, before it is copied. So a flood of malformed or excess input
// costs the CRC of each message and no memory (issue 19).
void IngestStage::inputLoop(PacketSource& src) {
  const bool wait = ctx_.mode->backpressure() == Backpressure::kWait;
  std::span<const std::uint8_t> packet;
  while (!ctx_.stopping()) {
    if (!src.nextView(packet, 200)) {
      if (src.done()) break;
      continue;
    }
    const auto arrival = SteadyClock::now();
    const auto framing = telemetry::checkFraming(packet);
    const std::size_t cost = rawPacketBytes(framing ? 0 : packet.size());
    if (wait) {
      if (!raw_.waitForRoom(cost)) break;
    } else if (!raw_.hasRoomFor(cost)) {
      countIngestDrop(packet);
      continue;
    }
    RawPacket p;
    p.arrival = arrival;
    if (framing) {
      p.origin = Origin::kRejected;
      p.reason = *framing;
      p.apid = apidOf(packet);
    } else {
      p.bytes.assign(packet.begin(), packet.end());
    }
    if (wait) {
      if (!raw_.push(std::move(p), cost)) break;
    } else if (!raw_.tryPush(std::move(p), cost)) {  // another input thread took the room meanwhile
      countIngestDrop(packet);
    }
  }
}

// Live, a packet's room in its spacecraft's queue is decided before it is decoded (admit()), so
// that a packet dropped for lack of room never reaches the tracker: the tracker sees the gap and
// reports it with its missing samples, and every sample index stays accounted for. What the
// front end releases is then queued whatever the bound (forcePush): at most the packets the
// re-ordering window held beyond it. Replay and the journal re-run wait for room instead.
void IngestStage::route(int sc, WorkItem item) {
  auto it = channels_.find(sc);
  if (it == channels_.end()) {
    const auto n = unconfigured_.fetch_add(1) + 1;
    ctx_.metrics->packetDropped(DropReason::kUnconfiguredSpacecraft, sc);
    std::uint64_t suppressed = 0;
    if (ctx_.log->rateLimit("unconfigured." + std::to_string(sc), DaemonContext::kWarnEvery,
                            suppressed))
      ctx_.log->log(LogLevel::kWarning, "unconfigured_spacecraft",
                    {{"sc", sc},
                     {"items_total", n},
                     {"suppressed", suppressed},
                     {"detail",
                      "a valid packet of a spacecraft not in the configuration: ignored "
                      "(staff_packets_dropped_total)"}});
    return;
  }
  BoundedQueue<WorkItem>& q = it->second->queue;
  const std::size_t cost = workItemBytes(item);
  if (ctx_.mode->backpressure() == Backpressure::kWait || item.fromJournal ||
      !ctx_.pipelinesReady.load())
    q.push(std::move(item), cost);
  else
    q.forcePush(std::move(item), cost);
  ctx_.metrics->queueDepth(sc, static_cast<double>(q.size()));
}

// Live: whether a packet of a configured spacecraft fits into that spacecraft's queue; if not it
// is dropped here, before decoding, and counted (pipeline_queue_full).
bool IngestStage::admit(const RawPacket& p) {
  if (ctx_.mode->backpressure() == Backpressure::kWait || p.origin != Origin::kLive) return true;
  const auto entry = fe_.apidMap().find(apidOf(p.bytes));
  if (!entry) return true;  // the decoder rejects it (apid)
  auto it = channels_.find(entry->spacecraft);
  if (it == channels_.end()) return true;  // valid or not, it goes no further than the front end
  const std::size_t cost = decodedBytesEstimate(p.bytes, entry->kind);
  BoundedQueue<WorkItem>& q = it->second->queue;
  if (q.hasRoomFor(cost)) return true;
  if (!ctx_.pipelinesReady.load()) {  // still preparing: wait for it rather than drop (see run())
    q.waitForRoom(cost);
    return true;
  }
  const int sc = entry->spacecraft;
  const auto n = it->second->counters.queueDropped.fetch_add(1) + 1;
  ctx_.metrics->packetDropped(DropReason::kPipelineQueueFull, sc);
  std::uint64_t suppressed = 0;
  if (ctx_.log->rateLimit("pipeline_queue_full." + std::to_string(sc), DaemonContext::kWarnEvery,
                          suppressed))
    ctx_.log->log(LogLevel::kWarning, "pipeline_queue_full",
                  {{"sc", sc},
                   {"dropped_total", n},
                   {"suppressed", suppressed},
                   {"detail",
                    "calibration behind: packet dropped before decoding (a gap follows; "
                    "staff_packets_dropped_total)"}});
  return false;
}

// The items the last front-end call released, counted and routed to their spacecraft.
void IngestStage::deliver(SteadyClock::time_point arrival) {
  for (auto& item : items_) {
    const int sc = telemetry::itemSpacecraft(item);
    if (const auto* t = std::get_if<telemetry::TrackedScience>(&item)) {
      ctx_.metrics->samplesDecoded(sc, t->packet.n);
      if (auto c = channels_.find(sc); c != channels_.end()) {
        c->second->counters.decoded.fetch_add(t->packet.n);
        c->second->counters.lastPacketTt2000.store(t->packet.t0);
      }
      if (t->start) {
        ctx_.metrics->segmentStarted(sc);
        if (t->start->missingSamples && *t->start->missingSamples > 0)
          ctx_.metrics->missingSamples(sc, static_cast<std::uint64_t>(*t->start->missingSamples));
      }
    }
    route(sc, WorkItem{std::move(item), arrival, fromJournal_});
  }
  items_.clear();
}

// The verdicts of a front-end call: the offered packet's (when `o` is set: accepted, rejected, or
// held and decided later) and those on packets it held before (fe.resolved()), and the time steps
// it confirmed (ICD 8 v1.2).
void IngestStage::settle(const telemetry::PacketOutcome* o) {
  if (o && o->accepted)
    packetAccepted(*o);
  else if (o && !o->held)
    packetRejected(*o);
  for (const auto& r : fe_.resolved()) {
    if (r.accepted)
      packetAccepted(r);
    else
      packetRejected(r);
  }
  for (const auto& step : fe_.timeSteps()) timeStep(step);
}

void IngestStage::endIdleSegment(int sc, SteadyClock::time_point at) {
  if (fe_.endSegments(sc, items_) == 0) return;
  // Journalled before the items go on, so that a re-run ends the segment at the same point.
  if (!fromJournal_ && ctx_.journal) ctx_.journal->markFlush(journaled_, sc);
  settle(nullptr);
  deliver(at);
  route(sc, WorkItem{IdleFlush{}, at, fromJournal_});
  ctx_.metrics->idleFlush(sc);
  ctx_.metrics->spacecraftReceiving(sc, false);
  ctx_.log->log(LogLevel::kInfo, "idle_flush",
                {{"sc", sc},
                 {"journal", fromJournal_ ? "1" : "0"},
                 {"detail",
                  "no science input for tracker.idle_flush_s: the segment is ended and published "
                  "(the next packet starts a new one)"}});
}

// End of a pass (tracker.idle_flush_s, live only): a spacecraft whose science input has been
// silent that long has its segment ended as at a gap. Silence is measured on the input's clock:
// the arrival of the packet being decoded, or now when none waits, so a decode thread that was
// held up (FFTW planning at the start) does not see silence where there was none. While the
// journal re-runs, only its recorded idle flushes apply.
void IngestStage::checkIdle(SteadyClock::time_point inputClock) {
  if (!ctx_.mode->idleFlushes() || ctx_.config.idleFlushS <= 0.0 || rerunning_) return;
  const auto idleAfter = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(ctx_.config.idleFlushS));
  for (auto& [sc, last] : lastScience_) {
    if (inputClock - last < idleAfter || !fe_.segmentOpen(sc)) continue;
    fromJournal_ = false;
    endIdleSegment(sc, inputClock);
  }
}

void IngestStage::publishSnapshot() {
  std::lock_guard lock(snapshotMu_);
  snapshot_ = fe_.counters();
}

telemetry::FrontEndCounters IngestStage::frontEndCounters() const {
  std::lock_guard lock(snapshotMu_);
  return snapshot_;
}

void IngestStage::decodeLoop() {
  const auto reorderTimeout = std::chrono::duration<double>(ctx_.config.reorderTimeoutS);
  rerunning_ = ctx_.journalStart.recovering;
  for (const auto& [sc, ch] : channels_) lastScience_[sc] = SteadyClock::now();
  for (;;) {
    auto p = raw_.pop(std::chrono::milliseconds(100));
    if (p) {
      handle(*p);
      continue;
    }
    if (raw_.closedAndEmpty()) break;
    if (fe_.held() > 0 && SteadyClock::now() - lastPacket_ > reorderTimeout) {
      fe_.flush(items_);
      // Journalled, so that a re-run releases the same items at the same point.
      if (ctx_.journal) ctx_.journal->markFlush(journaled_);
      fromJournal_ = false;
      settle(nullptr);
      deliver(SteadyClock::now());
    }
    checkIdle(SteadyClock::now());
  }
  fe_.flush(items_);
  settle(nullptr);
  deliver(SteadyClock::now());
  publishSnapshot();
  for (auto& [sc, ch] : channels_) ch->queue.close();
}

// One item of the raw queue on the decode thread: a journal marker or end, or a packet.
void IngestStage::handle(RawPacket& p) {
  lastPacket_ = p.arrival;
  fromJournal_ = p.origin == Origin::kJournal || p.origin == Origin::kFlushMarker;
  if (p.origin == Origin::kFlushMarker) {
    if (p.idleSpacecraft > 0) {
      endIdleSegment(p.idleSpacecraft, p.arrival);
      return;
    }
    fe_.flush(items_);
    settle(nullptr);
    deliver(p.arrival);
    return;
  }
  if (p.origin == Origin::kJournalEnd) {
    for (const auto& [sc, ch] : channels_) route(sc, WorkItem{JournalEnd{}, p.arrival, true});
    rerunning_ = false;
    for (auto& [sc, last] : lastScience_) last = SteadyClock::now();
    return;
  }
  checkIdle(p.arrival);
  if (admit(p)) takePacket(p);
}

void IngestStage::takePacket(RawPacket& p) {
  telemetry::PacketOutcome o;
  if (p.origin == Origin::kRejected) {
    fe_.countRejected(p.reason);
    o.reason = p.reason;
    o.apid = p.apid;
  } else {
    o = fe_.push(p.bytes, items_);
    if (o.taken && o.kind == telemetry::PacketKind::kScience)
      if (auto it = lastScience_.find(o.spacecraft); it != lastScience_.end()) {
        it->second = p.arrival;
        if (p.origin == Origin::kLive) ctx_.metrics->spacecraftReceiving(o.spacecraft, true);
      }
  }
  if (o.taken) {
    // Only packets the front end takes (released, or held: a re-ordering wait or a time
    // candidate, ICD 8 v1.2) change its state or the pipelines', and only they re-read as the
    // same packets (a garbage message would not): the journal holds exactly those, before their
    // items go to the workers, so that anything published derives from journalled input and a
    // re-run decides every held packet as this run did.
    ++journaled_;
    if (ctx_.journal && p.origin == Origin::kLive && !ctx_.journal->append(p.bytes)) {
      ctx_.metrics->journalPacketsNotWritten(1);
      ctx_.checkJournal();
    }
  }
  settle(&o);
  deliver(p.arrival);
  publishSnapshot();
}

void IngestStage::abandon() {
  for (auto& [sc, ch] : channels_) ch->queue.close();
  while (!raw_.closedAndEmpty()) raw_.pop(std::chrono::milliseconds(100));
}

void IngestStage::packetAccepted(const telemetry::PacketOutcome& o) {
  ctx_.metrics->packetReceived(o.spacecraft, o.kind);
  ctx_.metrics->lastPacketTimestamp(o.spacecraft, unixNowS());
}

void IngestStage::timeStep(const telemetry::TimeStepEvent& step) {
  ctx_.metrics->timeStep(step.spacecraft, step.kind);
  if (auto c = channels_.find(step.spacecraft); c != channels_.end())
    c->second->counters.timeSteps.fetch_add(1);
  const std::string kind(telemetry::packetKindName(step.kind));
  std::uint64_t suppressed = 0;
  if (ctx_.log->rateLimit("time_step." + std::to_string(step.spacecraft) + "." + kind,
                          DaemonContext::kWarnEvery, suppressed))
    ctx_.log->log(LogLevel::kWarning, "time_step",
                  {{"sc", step.spacecraft},
                   {"kind", kind},
                   {"apid", apidHex(step.apid)},
                   {"suppressed", suppressed},
                   {"detail",
                    "the stream's time base changed, confirmed by the packets that followed (ICD "
                    "8 v1.2)"}});
}

// A rejected packet: counted, logged (rate-limited) and reported on the spacecraft's event topic
// (coalesced: at most one event a second per spacecraft and reason).
void IngestStage::packetRejected(const telemetry::PacketOutcome& o) {
  // Attribute the rejection to a spacecraft when its APID is known (metric, event topic).
  int sc = o.spacecraft;
  if (sc == 0) {
    if (auto e = fe_.apidMap().find(o.apid)) sc = e->spacecraft;
  }
  ctx_.metrics->packetRejected(o.reason, sc);
  const std::string reasonName(telemetry::rejectReasonName(o.reason));
  const auto count = fe_.counters().rejected[static_cast<std::size_t>(o.reason)];
  std::uint64_t suppressed = 0;
  if (ctx_.log->rateLimit("rejected." + reasonName, DaemonContext::kWarnEvery, suppressed))
    ctx_.log->log(LogLevel::kWarning, "packet_rejected",
                  {{"reason", reasonName},
                   {"apid", apidHex(o.apid)},
                   {"sc", sc},
                   {"total", count},
                   {"suppressed", suppressed}});
  const auto key = std::make_pair(sc, static_cast<int>(o.reason));
  const auto now = SteadyClock::now();
  if (sc != 0 && !fromJournal_ &&
      (lastNotice_.count(key) == 0 || now - lastNotice_[key] >= std::chrono::seconds(1))) {
    lastNotice_[key] = now;
    route(sc, WorkItem{RejectionNotice{reasonName, o.apid, count}, now});
  }
}

}  // namespace staff::transport
