// Telemetry front end.
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::telemetry {

std::uint64_t FrontEndCounters::rejectedTotal() const {
  std::uint64_t s = 0;
  for (auto v : rejected) s += v;
  return s;
}

TelemetryFrontEnd::TelemetryFrontEnd(ApidMap map, const TrackerConfig& tracker)
    : decoder_(std::move(map)), trackerConfig_(tracker) {
  trackerConfig_.validate();
}

std::size_t TelemetryFrontEnd::held() const {
  std::size_t n = 0;
  for (const auto& [apid, t] : science_) n += t.held();
  return n;
}

void TelemetryFrontEnd::account(const std::vector<TrackedScience>& released, std::vector<FrontEndItem>& out) {
  for (const TrackedScience& t : released) {
    counters_.samples += t.packet.n;
    if (t.start) {
      ++counters_.segments;
      if (t.start->reason != SegmentStartReason::kFirst) ++counters_.gaps;
      if (t.start->missingSamples) counters_.missingSamples += static_cast<std::uint64_t>(*t.start->missingSamples);
    }
    out.emplace_back(t);
  }
}

PacketOutcome TelemetryFrontEnd::push(std::span<const std::uint8_t> bytes, std::vector<FrontEndItem>& out) {
  ++counters_.packets;
  PacketOutcome o;
  if (bytes.size() >= kPrimaryHeaderSize) o.apid = parsePrimaryHeader(bytes.data()).apid;
  const DecodeStatus st = decoder_.decode(bytes);
  if (!st.ok) {
    o.reason = st.reason;
    ++counters_.rejected[static_cast<std::size_t>(st.reason)];
    return o;
  }
  o.kind = st.kind;
  if (st.nonzeroPadding) ++counters_.nonzeroPadding;
  TrackResult r = TrackResult::kTaken;
  switch (st.kind) {
    case PacketKind::kScience: {
      const SciencePacket& p = decoder_.science();
      o.spacecraft = p.spacecraft;
      auto [it, _] = science_.try_emplace(o.apid, trackerConfig_);
      released_.clear();
      const std::uint64_t reorderedBefore = it->second.stats().reordered;
      r = it->second.push(p, released_);
      counters_.reordered += it->second.stats().reordered - reorderedBefore;
      if (r == TrackResult::kTaken) account(released_, out);
      break;
    }
    case PacketKind::kSunPulse: {
      const SunPulsePacket& p = decoder_.sunPulse();
      o.spacecraft = p.spacecraft;
      auto [it, _] = aux_.try_emplace(o.apid, trackerConfig_);
      r = it->second.push(p.header.sequenceCount, p.time);
      if (r == TrackResult::kTaken) out.emplace_back(p);
      break;
    }
    case PacketKind::kAttitude: {
      const AttitudePacket& p = decoder_.attitude();
      o.spacecraft = p.spacecraft;
      auto [it, _] = aux_.try_emplace(o.apid, trackerConfig_);
      r = it->second.push(p.header.sequenceCount, p.time);
      if (r == TrackResult::kTaken) out.emplace_back(p);
      break;
    }
  }
  if (r == TrackResult::kDuplicate) {
    o.reason = RejectReason::kDuplicate;
    ++counters_.rejected[static_cast<std::size_t>(RejectReason::kDuplicate)];
    return o;
  }
  if (r == TrackResult::kLate) {
    o.reason = RejectReason::kLate;
    ++counters_.rejected[static_cast<std::size_t>(RejectReason::kLate)];
    return o;
  }
  o.accepted = true;
  ++counters_.accepted[static_cast<std::size_t>(st.kind) - 1];
  return o;
}

void TelemetryFrontEnd::countRejected(RejectReason reason) {
  ++counters_.packets;
  ++counters_.rejected[static_cast<std::size_t>(reason)];
}

void TelemetryFrontEnd::flush(std::vector<FrontEndItem>& out) {
  for (auto& [apid, t] : science_) {
    released_.clear();
    t.flush(released_);
    account(released_, out);
  }
}

}  // namespace staff::telemetry
