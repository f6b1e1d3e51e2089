// What staffd's threads hand each other (raw packets, per-spacecraft work items), what each costs
// against the queues' octet bounds, and the per-spacecraft channel: a worker's queue and counters.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "daemon/BoundedQueue.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::transport {

using SteadyClock = std::chrono::steady_clock;

// Where a raw packet comes from: the live input, the journal being re-run at a restart, a
// journal marker of a front-end hold-timeout or idle flush (no bytes), a packet the input thread
// rejected itself (no bytes: only the verdict travels, see IngestStage::inputLoop), or the end
// of the journal re-run (no bytes).
enum class Origin : std::uint8_t { kLive, kJournal, kFlushMarker, kRejected, kJournalEnd };

struct RawPacket {
  std::vector<std::uint8_t> bytes;
  SteadyClock::time_point arrival;
  Origin origin = Origin::kLive;
  telemetry::RejectReason reason = telemetry::RejectReason::kCrc;  // kRejected: why
  std::uint16_t apid = 0;                                          // kRejected: when readable
  int idleSpacecraft =
      0;  // kFlushMarker: 0 a hold-timeout flush, else this spacecraft's idle flush
};

// A rejected packet's reason, for the spacecraft's event topic (coalesced: at most one a second).
struct RejectionNotice {
  std::string reason;
  std::uint32_t apid = 0;
  std::uint64_t count = 0;
};

// Every item of the journal re-run is in a worker's queue before this one: the re-run must have
// reproduced at least the messages the checkpoint says were published.
struct JournalEnd {};

// Live: the spacecraft's science input was silent for tracker.idle_flush_s; its segment ends here
// (after the items its front end released on the idle flush).
struct IdleFlush {};

struct WorkItem {
  std::variant<telemetry::FrontEndItem, RejectionNotice, JournalEnd, IdleFlush> what;
  SteadyClock::time_point arrival;
  bool fromJournal = false;  // released while re-running the journal (restart re-prime)
};

// What a queued item costs against the octet bounds (queues.ingest_bytes, bytes_per_spacecraft):
// the octets it holds plus its bookkeeping (the item itself and its slot in the queue's deque).
constexpr std::size_t kQueueItemOverhead = 128;
inline std::size_t rawPacketBytes(std::size_t packetOctets) {
  return packetOctets + kQueueItemOverhead;
}
// A decoded science packet of n vector samples: 3 x 16-bit counts and a 32-bit flag word each.
std::size_t scienceItemBytes(std::size_t n);
// The octets a raw packet of this APID map entry occupies once decoded, from its n field (ICD 4:
// octets 17-18 of a science packet), before decoding it.
std::size_t decodedBytesEstimate(std::span<const std::uint8_t> p, telemetry::PacketKind kind);
std::size_t workItemBytes(const WorkItem& w);
// The APID of a packet whose primary header is there, else 0 (a drop's or rejection's sc label).
std::uint16_t apidOf(std::span<const std::uint8_t> p);

// Per-spacecraft counters written by the decode thread and the worker, read by the status thread.
struct ScCounters {
  std::atomic<std::uint64_t> decoded{0}, published{0}, segments{0}, missing{0}, queueDropped{0},
      timeSteps{0};
  std::atomic<double> spinPeriod{std::nan("")}, bPerp{std::nan("")};
  std::atomic<std::int64_t> lastPacketTt2000{0};
  std::atomic<int> rate{-1};  // core::BitRate of the current segment, -1 before the first
};

// One configured spacecraft's hand-over: the decode thread pushes into `queue`, the spacecraft's
// worker pops; both and the status thread update or read `counters`. Thread-safe (the queue locks,
// the counters are atomics).
struct SpacecraftChannel {
  SpacecraftChannel(int spacecraft, std::size_t capacity, std::size_t byteCapacity)
      : sc(spacecraft), queue(capacity, byteCapacity) {}
  const int sc;
  BoundedQueue<WorkItem> queue;  // decoded items, bounded in items and octets
  ScCounters counters;
};

}  // namespace staff::transport
