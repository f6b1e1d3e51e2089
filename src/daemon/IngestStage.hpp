// staffd's ingest: the input threads (one per packet source) -> the raw queue -> the decode thread
// (TelemetryFrontEnd: framing, decoding, re-ordering, tracking; the journal; idle flushes) -> each
// spacecraft's channel.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <span>
#include <utility>
#include <vector>

#include "daemon/BoundedQueue.hpp"
#include "daemon/DaemonContext.hpp"
#include "daemon/DaemonQueues.hpp"
#include "net/PacketSource.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::transport {

// Stores the raw queue (bounded in packets and queues.ingest_bytes), the front end and the decode
// thread's state (items released, rejection notices sent, the last science per spacecraft, the
// journal position) and counters of what it dropped.
// Threads: inputLoop runs on one thread per source, decodeLoop on the decode thread, rerunJournal
// on run()'s thread before the live inputs start; the accessors below are thread-safe (atomics,
// the snapshot under a mutex, the queue locks).
// Live input never blocks: a full queue drops the packet and counts it. With
// Backpressure::kWait (replay) and while the journal re-runs, producers wait for room instead.
class IngestStage {
 public:
  // `channels`: every configured spacecraft's (owned by its worker; they outlive this stage).
  IngestStage(DaemonContext& ctx, std::map<int, SpacecraftChannel*> channels);

  // One thread per source: framing checked where the source received the packet, then queued.
  void inputLoop(PacketSource& src);
  // The decode thread, until the raw queue is closed and empty; then closes every channel.
  void decodeLoop();
  // Restart (DaemonContext::journalStart.recovering): the journal's packets, in order, with the
  // recorded hold-timeout and idle flushes, into the raw queue ahead of any live packet (the live
  // sources start afterwards; ZeroMQ holds their input). On run()'s thread.
  void rerunJournal();

  // The end of the input (run(): every input thread has ended).
  void closeInput() { raw_.close(); }
  // After a failure of the decode thread: the channels are closed (the workers end with what they
  // hold) and the raw queue is emptied so that no input thread waits for room before it sees the
  // stop.
  void abandon();

  // For the status reporter (any thread).
  telemetry::FrontEndCounters frontEndCounters() const;
  std::uint64_t ingestDropped() const { return rawDropped_.load(); }
  std::uint64_t unconfiguredItems() const { return unconfigured_.load(); }
  BoundedQueue<RawPacket>& rawQueue() { return raw_; }

 private:
  void countIngestDrop(std::span<const std::uint8_t> packet);
  bool admit(const RawPacket& p);
  void route(int sc, WorkItem item);
  void handle(RawPacket& p);
  void takePacket(RawPacket& p);
  void deliver(SteadyClock::time_point arrival);
  void settle(const telemetry::PacketOutcome* o);
  void endIdleSegment(int sc, SteadyClock::time_point at);
  void checkIdle(SteadyClock::time_point inputClock);
  void publishSnapshot();
  void packetAccepted(const telemetry::PacketOutcome& o);
  void packetRejected(const telemetry::PacketOutcome& o);
  void timeStep(const telemetry::TimeStepEvent& step);
  int spacecraftOf(std::uint16_t apid) const;

  DaemonContext& ctx_;
  std::map<int, SpacecraftChannel*> channels_;  // configured sc -> its channel (not owned)
  BoundedQueue<RawPacket> raw_{65536};          // input threads -> decode thread
  std::atomic<std::uint64_t> rawDropped_{0};    // ingest queue full (live)
  std::atomic<std::uint64_t> unconfigured_{0};  // valid items of a spacecraft not configured
  mutable std::mutex snapshotMu_;               // guards snapshot_
  telemetry::FrontEndCounters snapshot_;        // fe_.counters() after each packet

  // Decode thread only.
  telemetry::TelemetryFrontEnd fe_;             // framing, decoding, re-ordering, tracking
  std::vector<telemetry::FrontEndItem> items_;  // released by the last front-end call
  std::map<std::pair<int, int>, SteadyClock::time_point> lastNotice_;  // (sc, reason) -> event
  std::map<int, SteadyClock::time_point> lastScience_;       // configured sc -> last science taken
  SteadyClock::time_point lastPacket_ = SteadyClock::now();  // arrival of the last packet
  std::uint64_t journaled_ = 0;  // accepted packets of this run (journal re-run and live)
  bool fromJournal_ = false;     // the packet being delivered came from the journal
  bool rerunning_ = false;       // the journal re-runs (only its recorded idle flushes apply)
};

}  // namespace staff::transport
