// Telemetry front end: packet bytes -> decoded, continuity-tracked packets in stream order, with every
// rejection counted by reason. One per input (it holds a tracker per APID). No I/O.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <variant>
#include <vector>

#include "telemetry/ApidMap.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/StreamTracker.hpp"

namespace staff::telemetry {

using FrontEndItem = std::variant<TrackedScience, SunPulsePacket, AttitudePacket>;

struct FrontEndCounters {
  std::uint64_t packets = 0;                                   // packets offered
  std::array<std::uint64_t, 3> accepted{};                     // by kind: science, sun pulse, attitude
  std::array<std::uint64_t, kRejectReasonCount> rejected{};    // by reason
  std::uint64_t nonzeroPadding = 0;     // accepted packets whose pad bits were not zero (ICD 4)
  std::uint64_t samples = 0;            // vector samples released
  std::uint64_t segments = 0;
  std::uint64_t gaps = 0;
  std::uint64_t missingSamples = 0;
  std::uint64_t reordered = 0;

  std::uint64_t rejectedTotal() const;
};

// What happened to one offered packet.
struct PacketOutcome {
  bool accepted = false;
  PacketKind kind = PacketKind::kScience;     // when decoded
  RejectReason reason = RejectReason::kCrc;   // when not accepted
  std::uint16_t apid = 0;                     // when the header could be read
  std::uint8_t spacecraft = 0;                // when decoded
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
  // Releases every packet held for re-ordering.
  void flush(std::vector<FrontEndItem>& out);

  const FrontEndCounters& counters() const { return counters_; }
  std::size_t held() const;
  const ApidMap& apidMap() const { return decoder_.apidMap(); }

 private:
  void account(const std::vector<TrackedScience>& released, std::vector<FrontEndItem>& out);

  PacketDecoder decoder_;
  TrackerConfig trackerConfig_;
  std::map<std::uint16_t, ScienceStreamTracker> science_;  // per science APID
  std::map<std::uint16_t, AuxStreamTracker> aux_;          // per sun-pulse / attitude APID
  std::vector<TrackedScience> released_;                   // scratch, reused
  FrontEndCounters counters_;
};

}  // namespace staff::telemetry
