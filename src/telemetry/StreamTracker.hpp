// Stream continuity per APID (ICD 8): segments, gaps with missing samples, duplicates, late packets,
// and a bounded reorder window for science packets.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "telemetry/Packets.hpp"

namespace staff::telemetry {

struct TrackerConfig {
  // Science packets held while a missing sequence count may still arrive. A packet that arrives
  // after this many later packets have been held is "late". 0 disables re-ordering.
  int reorderWindowPackets = 8;
  // A packet whose first sample is within this of (previous first sample + n/fs) continues the
  // segment. 100 us: six times the CUC tick (15.3 us, rounding at both ends), a twentieth of an HBR
  // sample period (2.2 ms).
  std::int64_t timeToleranceNs = 100'000;
  // Recently taken packets remembered to tell duplicates (same count and time) from late packets.
  int duplicateHistory = 64;

  void validate() const;  // throws core::ConfigError naming the field
};

enum class SegmentStartReason : std::uint8_t {
  kFirst,          // first packet of the stream
  kSequenceJump,   // sequence count did not follow on (packets lost)
  kTimeJump,       // count followed on but the time did not
  kRateChange,     // NBR <-> HBR
};
const char* segmentStartReasonName(SegmentStartReason r);

// Why a new segment started and what is known to be missing before it.
struct SegmentStart {
  SegmentStartReason reason = SegmentStartReason::kFirst;
  std::uint32_t segment = 0;             // 1, 2, ... per stream
  std::int64_t gapNs = 0;                // first sample time minus the expected time (0 for kFirst)
  std::optional<std::int64_t> missingSamples;  // samples absent from the timeline, when computable
  std::optional<int> missingPackets;     // sequence counts skipped (modulo 16384), when a jump
  BitRate previousRate = BitRate::kNbr;
};

// A science packet released in stream order.
struct TrackedScience {
  SciencePacket packet;
  std::uint32_t segment = 0;              // segment number within this APID's stream
  std::int64_t firstIndexInSegment = 0;   // index of the packet's first sample in the segment
  std::optional<SegmentStart> start;      // set when this packet opens a segment
};

enum class TrackResult : std::uint8_t { kTaken, kDuplicate, kLate };

struct TrackerStats {
  std::uint64_t taken = 0;          // packets accepted (released or held)
  std::uint64_t duplicates = 0;
  std::uint64_t late = 0;
  std::uint64_t reordered = 0;      // packets released after a later one had arrived
  std::uint64_t segments = 0;
  std::uint64_t gaps = 0;           // segment starts other than the first
  std::uint64_t missingSamples = 0; // sum of computable missingSamples
};

// One science stream (one APID). Packets come in arrival order; `push` releases in stream order.
// Latency: none while counts follow on; at a sequence jump, up to reorderWindowPackets packets.
// Not thread-safe.
class ScienceStreamTracker {
 public:
  explicit ScienceStreamTracker(const TrackerConfig& config = {});

  TrackResult push(const SciencePacket& p, std::vector<TrackedScience>& released);
  // Releases every held packet (end of input, or a hold timeout in the daemon).
  void flush(std::vector<TrackedScience>& released);
  void reset();

  std::size_t held() const { return pending_.size(); }
  const TrackerStats& stats() const { return stats_; }

 private:
  struct Last {
    std::uint16_t seq = 0;
    core::Tt2000Ns t0 = 0;
    core::Tt2000Ns expectedNext = 0;  // t0 + n/fs, nearest ns
    BitRate rate = BitRate::kNbr;
    std::uint32_t segment = 0;
    std::int64_t nextIndex = 0;       // index in segment of the next sample
  };
  bool isDuplicate(std::uint16_t seq, core::Tt2000Ns t0) const;
  void release(SciencePacket&& p, std::vector<TrackedScience>& out);
  void drain(std::vector<TrackedScience>& out);

  TrackerConfig config_;
  std::optional<Last> last_;                 // the last released packet, if any
  std::vector<SciencePacket> pending_;       // held packets, sorted by t0, at most window + 1
  std::deque<std::pair<std::uint16_t, core::Tt2000Ns>> history_;  // recent (count, time) taken
  TrackerStats stats_;
};

// Sun-pulse and attitude streams: duplicates dropped; a packet not later than the last one taken is
// late (pulses feed the spin model in time order; there is no re-ordering for them).
class AuxStreamTracker {
 public:
  explicit AuxStreamTracker(const TrackerConfig& config = {});
  TrackResult push(std::uint16_t seq, core::Tt2000Ns time);
  void reset();
  const TrackerStats& stats() const { return stats_; }

 private:
  TrackerConfig config_;
  std::optional<core::Tt2000Ns> lastTime_;                       // time of the last packet taken
  std::deque<std::pair<std::uint16_t, core::Tt2000Ns>> history_;  // recent (count, time) taken
  TrackerStats stats_;
};

}  // namespace staff::telemetry
