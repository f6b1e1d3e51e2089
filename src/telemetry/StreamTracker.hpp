// Stream continuity per APID (ICD 8): segments, gaps with missing samples, duplicates, late
// packets, a bounded reorder window for science packets, and the time/count rule of ICD 8 v1.2: no
// single packet decides that a stream's time base has changed (docs/icd.md, section 9).
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <variant>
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
  // ICD 8 v1.2: a packet whose time does not follow on is a candidate; this many packets must then
  // follow on from it in count and time before the new time base is applied (a time step). 0
  // applies it at once (no protection against one corrupt or forged packet).
  int timeStepConfirmPackets = 2;

  void validate() const;  // throws core::ConfigError naming the field
};

enum class SegmentStartReason : std::uint8_t {
  kFirst,         // first packet of the stream
  kSequenceJump,  // sequence count did not follow on (packets lost)
  kTimeJump,      // count followed on but the time did not (a confirmed time step)
  kRateChange,    // NBR <-> HBR
  kAfterIdle,     // the first packet after an idle flush (endSegment) that otherwise follows on
  kSeek,          // the first packet after a replay seek (seek()): the stream starts afresh there
};
const char* segmentStartReasonName(SegmentStartReason r);

// Why a new segment started and what is known to be missing before it.
struct SegmentStart {
  SegmentStartReason reason = SegmentStartReason::kFirst;
  std::uint32_t segment = 0;  // 1, 2, ... per stream
  std::int64_t gapNs = 0;     // first sample time minus the expected time (0 for kFirst)
  std::optional<std::int64_t> missingSamples;  // samples absent from the timeline, when computable
  std::optional<int> missingPackets;  // sequence counts skipped (modulo 16384), when a jump
  BitRate previousRate = BitRate::kNbr;
  bool timeStep = false;  // the stream's time base changed here (confirmed, ICD 8 v1.2)
};

// A science packet released in stream order.
struct TrackedScience {
  SciencePacket packet;
  std::uint32_t segment = 0;             // segment number within this APID's stream
  std::int64_t firstIndexInSegment = 0;  // index of the packet's first sample in the segment
  std::optional<SegmentStart> start;     // set when this packet opens a segment
};

// kTaken: the tracker took the packet: released now, held (re-ordering, or a time candidate), or
// rejected later in the same call (see TrackerEvents). kDuplicate, kLate: rejected on arrival.
enum class TrackResult : std::uint8_t { kTaken, kDuplicate, kLate };

// A packet the tracker had taken and then rejected (kLate or kTimeOutlier).
struct TrackedRejection {
  std::uint16_t sequenceCount = 0;
  core::Tt2000Ns time = 0;  // first sample (science) or packet time (sun pulse, attitude)
  RejectReason reason = RejectReason::kTimeOutlier;
};

// What the last push() or flush() decided besides the packets it released.
struct TrackerEvents {
  std::vector<TrackedRejection> rejected;  // taken packets rejected in this call
  int timeSteps = 0;                       // time steps confirmed in this call
};

struct TrackerStats {
  std::uint64_t taken = 0;  // packets released
  std::uint64_t duplicates = 0;
  std::uint64_t late = 0;          // on arrival, or a held straggler that nothing followed on from
  std::uint64_t timeOutliers = 0;  // candidates refuted (or not confirmed when the input ended)
  std::uint64_t timeSteps = 0;     // candidates confirmed: the time base changed
  std::uint64_t reordered = 0;     // packets released after a later one had arrived
  std::uint64_t segments = 0;
  std::uint64_t gaps = 0;            // segment starts but the first and those after an idle flush
  std::uint64_t missingSamples = 0;  // sum of computable missingSamples
};

// One science stream (one APID). Packets come in arrival order; `push` releases in stream order.
// The stream's position is the last packet released (advanced over the counts of rejected time
// outliers). A packet either fits the position (follows on in count and time, or a sequence jump
// whose time is where the skipped packets would have put it: a loss), is a straggler (count at
// most reorderWindowPackets + 1 behind the position, time before it: late), or is a time candidate.
// A candidate and the packets that follow on from it are held until timeStepConfirmPackets of them
// have come (a time step: released as a new segment) or a packet that fits the position comes (the
// candidate and its followers are rejected as time outliers). Latency: none while counts and times
// follow on; at a sequence jump, up to reorderWindowPackets packets; at a time candidate, up to
// timeStepConfirmPackets packets. Not thread-safe.
class ScienceStreamTracker {
 public:
  explicit ScienceStreamTracker(const TrackerConfig& config = {});

  TrackResult push(const SciencePacket& p, std::vector<TrackedScience>& released);
  // End of input, or a hold timeout in the daemon: a candidate not yet confirmed is rejected as a
  // time outlier (one packet, or fewer than timeStepConfirmPackets + 1, never decides the time
  // base), then every packet held for re-ordering is released.
  void flush(std::vector<TrackedScience>& released);
  // The stream went silent (the daemon's tracker.idle_flush_s): flush(), then the segment is
  // over, so the next packet released opens a new one (reason kAfterIdle when nothing else, a
  // jump or a rate change, starts it). The position is kept: a count or time jump at the resumption
  // is still reported with its missing samples. No-op on a stream with nothing released yet.
  void endSegment(std::vector<TrackedScience>& released);
  // A packet has been released since the start or the last endSegment().
  bool segmentOpen() const { return last_.has_value() && !segmentEnded_; }
  void reset();
  // A replay seek (docs/operations.md, "Replay control"): flush(), then the position is forgotten
  // as at the start, so that the next packet, earlier or later, opens a new segment (reason kSeek,
  // not a gap) numbered after the last one. Statistics are kept.
  void seek(std::vector<TrackedScience>& released);

  std::size_t held() const { return pending_.size() + chain_.size(); }
  const TrackerStats& stats() const { return stats_; }
  const TrackerEvents& events() const { return events_; }

 private:
  struct Last {  // the last released packet
    std::uint16_t seq = 0;
    core::Tt2000Ns t0 = 0;
    core::Tt2000Ns expectedNext = 0;  // t0 + n/fs, nearest ns
    BitRate rate = BitRate::kNbr;
    std::uint32_t segment = 0;
    std::int64_t nextIndex = 0;  // index in segment of the next sample
  };
  struct Position {  // what a new packet is judged against
    std::uint16_t seq = 0;
    core::Tt2000Ns expectedNext = 0;
    core::Tt2000Ns lengthNs = 0;   // n/fs of the last packet released
    BitRate rate = BitRate::kNbr;  // its rate
  };
  enum class Fit : std::uint8_t { kFollows, kJump, kStraggler, kNone };

  Fit fit(const SciencePacket& p) const;
  std::uint16_t ahead(std::uint16_t seq) const;  // counts from the position's to seq, mod 16384
  bool isDuplicate(std::uint16_t seq, core::Tt2000Ns t0) const;
  void reject(const SciencePacket& p);
  template <class Pred>
  void rejectPendingIf(const Pred& pred);  // rejects and removes the held packets matching pred
  void rejectChain(const SciencePacket* refuter);
  void confirmChain(std::vector<TrackedScience>& out);
  void insertPending(const SciencePacket& p);
  void release(SciencePacket&& p, bool timeStep, std::vector<TrackedScience>& out);
  void drain(bool force, std::vector<TrackedScience>& out);

  TrackerConfig config_;
  std::optional<Last> last_;            // the last released packet, if any
  bool segmentEnded_ = false;           // endSegment() since the last release
  bool seekPending_ = false;            // seek() since the last release: it opens a kSeek segment
  std::uint32_t segmentBase_ = 0;       // segments numbered before the last seek()
  Position pos_;                        // valid when last_ is set
  std::vector<SciencePacket> pending_;  // held for re-ordering (fit the position), unordered
  std::vector<SciencePacket> chain_;    // a time candidate and the packets following on from it
  std::deque<std::pair<std::uint16_t, core::Tt2000Ns>> history_;  // recent (count, time) released
  TrackerStats stats_;
  TrackerEvents events_;
};

enum class AuxKind : std::uint8_t { kSunPulse, kAttitude, kFgm };
using AuxPacket = std::variant<SunPulsePacket, AttitudePacket, FgmPacket>;

// Sun-pulse, attitude and FGM streams: no re-ordering; duplicates dropped; the time/count rule of
// ICD 8 v1.2 as for science. A sun pulse fits the position when its time is a whole number of spins
// after the last pulse released (the reported periods, within a fiftieth of a spin) and at most
// kMaxPulseGapNs later; an attitude packet fits when it is later; an FGM packet (ICD 10) fits as a
// science packet does: its count follows on and its time is the last one's plus n sample periods
// (within timeToleranceNs), or its count jumps by d and its time is where d - 1 skipped packets as
// long as the last one would have put it (each within the tolerance; with another sample period,
// anywhere up to d - 1 packets of kMaxFgmPacketNs). FGM packets have no segments (ICD 10). A packet
// neither fitting nor a straggler is a candidate, held with the packets that follow on from it
// (count + 1, fitting it) until timeStepConfirmPackets of them have come (released: a time step) or
// a packet fitting the position comes (rejected as time outliers). Not thread-safe.
class AuxStreamTracker {
 public:
  // Longest sun-pulse gap that still fits without confirmation: the spin model's default bridge
  // (frames::SpinPhaseModelConfig::maxBridgeS); longer, the whole number of spins is not told.
  static constexpr core::Tt2000Ns kMaxPulseGapNs = 600'000'000'000;
  // Allowance, in spins, for a pulse time against the reported periods (7.2 degrees: far more than
  // sun-sensor jitter, which the spin model judges to 0.1 degree; a random time passes 1 in 25).
  static constexpr double kPulseToleranceTurns = 0.02;
  // Longest FGM packet: 2048 vectors at 4 s (spin resolution, the slowest FGM product ICD 10
  // names).
  static constexpr core::Tt2000Ns kMaxFgmPacketNs = 2048LL * 4'000'000'000;

  explicit AuxStreamTracker(AuxKind kind, const TrackerConfig& config = {});
  TrackResult push(const AuxPacket& p, std::vector<AuxPacket>& released);
  // End of input or a hold timeout: an unconfirmed candidate is rejected as a time outlier.
  void flush();
  void reset();
  // A replay seek: flush(), then the position is forgotten as at the start (statistics kept).
  void seek();
  std::size_t held() const { return chain_.size(); }
  const TrackerStats& stats() const { return stats_; }
  const TrackerEvents& events() const { return events_; }

 private:
  struct Key {
    std::uint16_t seq = 0;
    core::Tt2000Ns time = 0;
    std::uint32_t periodUs = 0;   // sun pulses: the reported spin period; FGM: the sample period
    core::Tt2000Ns lengthNs = 0;  // FGM: n sample periods
  };
  static Key keyOf(const AuxPacket& p);
  bool fits(const Key& from, const Key& p) const;  // p continues from `from` (any count ahead)
  void rejectChain();
  void release(const AuxPacket& p, std::vector<AuxPacket>& out);

  AuxKind kind_;
  TrackerConfig config_;
  std::optional<Key> last_;                                       // the last packet released
  std::vector<AuxPacket> chain_;                                  // a candidate and its followers
  std::deque<std::pair<std::uint16_t, core::Tt2000Ns>> history_;  // recent (count, time) released
  TrackerStats stats_;
  TrackerEvents events_;
};

}  // namespace staff::telemetry
