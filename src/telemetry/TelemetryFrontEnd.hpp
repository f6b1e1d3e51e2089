// Telemetry front end: packet bytes -> decoded, continuity-tracked packets in stream order, with
// every rejection counted by reason. One per input (it holds a tracker per APID). No I/O.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <type_traits>
#include <variant>
#include <vector>

#include "telemetry/ApidMap.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/StreamTracker.hpp"

namespace staff::telemetry {

using FrontEndItem = std::variant<TrackedScience, SunPulsePacket, AttitudePacket, FgmPacket>;

// The spacecraft a front-end item belongs to.
inline int itemSpacecraft(const FrontEndItem& item) {
  return std::visit(
      [](const auto& x) -> int {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, TrackedScience>)
          return x.packet.spacecraft;
        else
          return x.spacecraft;
      },
      item);
}

struct FrontEndCounters {
  std::uint64_t packets = 0;  // packets offered
  std::array<std::uint64_t, kPacketKindCount>
      accepted{};  // by kind: science, sun pulse, attitude, FGM
  std::array<std::uint64_t, kRejectReasonCount> rejected{};  // by reason
  std::array<std::uint64_t, kPacketKindCount>
      timeSteps{};                   // confirmed time steps, by kind (ICD 8 v1.2)
  std::uint64_t nonzeroPadding = 0;  // accepted packets whose pad bits were not zero (ICD 4)
  std::uint64_t samples = 0;         // vector samples released
  std::uint64_t fgmVectors = 0;      // FGM vectors released (ICD 10)
  std::uint64_t fgmInvalidVectors =
      0;  // of those, flagged invalid (a NaN component): not to be used
  std::uint64_t segments = 0;
  std::uint64_t gaps = 0;
  std::uint64_t missingSamples = 0;
  std::uint64_t reordered = 0;

  // Once nothing is held (after flush()), accepted + rejected == packets.
  std::uint64_t rejectedTotal() const;
};

// What happened to one offered packet. A packet is accepted when it is released into its stream;
// a packet the tracker holds (waiting for a missing count, or a time candidate with the packets
// that follow on from it, ICD 8 v1.2) is `held`, and its verdict, accepted or rejected, comes in
// resolved() of the call that decides it. Every offered packet ends accepted or rejected, once.
struct PacketOutcome {
  bool accepted = false;  // released now
  bool held = false;      // taken, decided by a later call
  bool taken = false;     // the tracker took it (accepted, held, or rejected after it was taken):
                          // the input the stream's state depends on (the daemon journals these)
  PacketKind kind = PacketKind::kScience;    // when decoded
  RejectReason reason = RejectReason::kCrc;  // when neither accepted nor held
  std::uint16_t apid = 0;                    // when the header could be read
  std::uint8_t spacecraft = 0;               // when decoded
  std::uint16_t sequenceCount = 0;           // when decoded
  core::Tt2000Ns time = 0;                   // when decoded: first sample (science), packet time
};

// A confirmed change of a stream's time base (ICD 8 v1.2: the on-board clock stepped).
struct TimeStepEvent {
  std::uint16_t apid = 0;
  std::uint8_t spacecraft = 0;
  PacketKind kind = PacketKind::kScience;
};

class TelemetryFrontEnd {
 public:
  TelemetryFrontEnd(ApidMap map, const TrackerConfig& tracker = {});

  // Decodes and tracks one packet; appends what it releases, in stream order, to `out`.
  PacketOutcome push(std::span<const std::uint8_t> bytes, std::vector<FrontEndItem>& out);
  // Counts a packet that was offered and rejected for `reason` before it got here (staffd's input
  // threads check the framing themselves, checkFraming): counters() then read as if push() had
  // rejected it. Only for reasons checkFraming gives; changes no tracking state.
  void countRejected(RejectReason reason);
  // Decides every held packet (end of input, or the daemon's hold timeout): unconfirmed time
  // candidates are rejected as time outliers, packets held for re-ordering are released.
  void flush(std::vector<FrontEndItem>& out);
  // The spacecraft's science input went silent (staffd's tracker.idle_flush_s): each of its
  // science streams releases what it holds (as flush() does) and ends its segment, so that the next
  // packet opens a new one (ScienceStreamTracker::endSegment). Returns the streams whose open
  // segment was ended (0: none was open). Sun-pulse and attitude streams are left alone.
  int endSegments(int spacecraft, std::vector<FrontEndItem>& out);
  // A replay seek (staffd's control socket): every stream releases what it holds (as flush()
  // does) and forgets its position, so that the packets of the new place, earlier or later, open
  // a new segment per science stream (reason kSeek: no gap, numbered on) and the sun-pulse,
  // attitude and FGM streams start afresh. Counters are kept.
  void seek(std::vector<FrontEndItem>& out);
  // Whether any science stream of the spacecraft has an open segment.
  bool segmentOpen(int spacecraft) const;

  // The verdicts the last push() or flush() reached on packets that earlier calls had held.
  const std::vector<PacketOutcome>& resolved() const { return resolved_; }
  // The time steps the last push() or flush() confirmed.
  const std::vector<TimeStepEvent>& timeSteps() const { return timeSteps_; }

  const FrontEndCounters& counters() const { return counters_; }
  std::size_t held() const;
  const ApidMap& apidMap() const { return decoder_.apidMap(); }

 private:
  void account(const std::vector<TrackedScience>& released, std::vector<FrontEndItem>& out);
  // Counts what a tracker call decided; `pushed`, when set, is the outcome of the packet offered.
  void settle(std::uint16_t apid, PacketKind kind,
              const std::vector<std::pair<std::uint16_t, core::Tt2000Ns>>& released,
              const TrackerEvents& events, PacketOutcome* pushed, std::uint16_t seq,
              core::Tt2000Ns time);
  void releaseScience(std::uint16_t apid, std::vector<FrontEndItem>& out, PacketOutcome* pushed,
                      std::uint16_t seq, core::Tt2000Ns time);
  void releaseAux(std::uint16_t apid, PacketKind kind, const AuxStreamTracker& tracker,
                  std::vector<FrontEndItem>& out, PacketOutcome* pushed, std::uint16_t seq,
                  core::Tt2000Ns time);
  // flush() and seek(): each stream's tracker releases by `science(tracker, released_)` or
  // `aux(tracker)`, and what it released is counted (defined in the .cpp, used only there).
  template <class ScienceRelease, class AuxRelease>
  void releaseEvery(std::vector<FrontEndItem>& out, ScienceRelease science, AuxRelease aux);

  PacketDecoder decoder_;
  TrackerConfig trackerConfig_;
  std::map<std::uint16_t, ScienceStreamTracker> science_;  // per science APID
  std::map<std::uint16_t, AuxStreamTracker> aux_;          // per sun-pulse / attitude / FGM APID
  std::vector<TrackedScience> released_;                   // scratch, reused
  std::vector<AuxPacket> releasedAux_;                     // scratch, reused
  std::vector<std::pair<std::uint16_t, core::Tt2000Ns>> keys_;  // scratch: (count, time) released
  std::vector<PacketOutcome> resolved_;
  std::vector<TimeStepEvent> timeSteps_;
  FrontEndCounters counters_;
};

}  // namespace staff::telemetry
