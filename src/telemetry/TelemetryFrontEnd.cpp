// Telemetry front end.
#include "telemetry/TelemetryFrontEnd.hpp"

#include <type_traits>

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
  for (const auto& [apid, t] : aux_) n += t.held();
  return n;
}

void TelemetryFrontEnd::account(const std::vector<TrackedScience>& released,
                                std::vector<FrontEndItem>& out) {
  for (const TrackedScience& t : released) {
    counters_.samples += t.packet.n;
    if (t.start) {
      ++counters_.segments;
      if (t.start->reason != SegmentStartReason::kFirst &&
          t.start->reason != SegmentStartReason::kAfterIdle &&
          t.start->reason != SegmentStartReason::kSeek)
        ++counters_.gaps;
      if (t.start->missingSamples)
        counters_.missingSamples += static_cast<std::uint64_t>(*t.start->missingSamples);
    }
    out.emplace_back(t);
  }
}

void TelemetryFrontEnd::settle(
    std::uint16_t apid, PacketKind kind,
    const std::vector<std::pair<std::uint16_t, core::Tt2000Ns>>& released,
    const TrackerEvents& events, PacketOutcome* pushed, std::uint16_t seq, core::Tt2000Ns time) {
  const auto entry = decoder_.apidMap().find(apid);
  PacketOutcome later;
  later.taken = true;
  later.kind = kind;
  later.apid = apid;
  later.spacecraft = entry ? entry->spacecraft : 0;
  bool pushedDecided = false;
  for (const auto& [s, t] : released) {
    ++counters_.accepted[static_cast<std::size_t>(kind) - 1];
    if (pushed && s == seq && t == time) {
      pushed->accepted = true;
      pushedDecided = true;
    } else {
      PacketOutcome o = later;
      o.accepted = true;
      o.sequenceCount = s;
      o.time = t;
      resolved_.push_back(o);
    }
  }
  for (const TrackedRejection& r : events.rejected) {
    ++counters_.rejected[static_cast<std::size_t>(r.reason)];
    if (pushed && r.sequenceCount == seq && r.time == time) {
      pushed->reason = r.reason;
      pushedDecided = true;
    } else {
      PacketOutcome o = later;
      o.reason = r.reason;
      o.sequenceCount = r.sequenceCount;
      o.time = r.time;
      resolved_.push_back(o);
    }
  }
  if (pushed) {
    pushed->taken = true;
    pushed->held = !pushedDecided;
  }
  for (int i = 0; i < events.timeSteps; ++i) {
    ++counters_.timeSteps[static_cast<std::size_t>(kind) - 1];
    timeSteps_.push_back({apid, later.spacecraft, kind});
  }
}

void TelemetryFrontEnd::releaseScience(std::uint16_t apid, std::vector<FrontEndItem>& out,
                                       PacketOutcome* pushed, std::uint16_t seq,
                                       core::Tt2000Ns time) {
  account(released_, out);
  keys_.clear();
  for (const TrackedScience& t : released_)
    keys_.emplace_back(t.packet.header.sequenceCount, t.packet.t0);
  settle(apid, PacketKind::kScience, keys_, science_.at(apid).events(), pushed, seq, time);
}

void TelemetryFrontEnd::releaseAux(std::uint16_t apid, PacketKind kind,
                                   const AuxStreamTracker& tracker, std::vector<FrontEndItem>& out,
                                   PacketOutcome* pushed, std::uint16_t seq, core::Tt2000Ns time) {
  keys_.clear();
  for (const AuxPacket& a : releasedAux_) {
    std::visit(
        [&](const auto& x) {
          keys_.emplace_back(x.header.sequenceCount, x.time);
          if constexpr (std::is_same_v<std::decay_t<decltype(x)>, FgmPacket>) {
            counters_.fgmVectors += x.n;
            counters_.fgmInvalidVectors += x.invalidVectors;
          }
          out.emplace_back(x);
        },
        a);
  }
  settle(apid, kind, keys_, tracker.events(), pushed, seq, time);
}

PacketOutcome TelemetryFrontEnd::push(std::span<const std::uint8_t> bytes,
                                      std::vector<FrontEndItem>& out) {
  resolved_.clear();
  timeSteps_.clear();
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
      o.sequenceCount = p.header.sequenceCount;
      o.time = p.t0;
      auto [it, _] = science_.try_emplace(o.apid, trackerConfig_);
      released_.clear();
      const std::uint64_t reorderedBefore = it->second.stats().reordered;
      r = it->second.push(p, released_);
      counters_.reordered += it->second.stats().reordered - reorderedBefore;
      if (r == TrackResult::kTaken) releaseScience(o.apid, out, &o, p.header.sequenceCount, p.t0);
      break;
    }
    case PacketKind::kSunPulse:
    case PacketKind::kAttitude:
    case PacketKind::kFgm: {
      const AuxKind kind = st.kind == PacketKind::kSunPulse   ? AuxKind::kSunPulse
                           : st.kind == PacketKind::kAttitude ? AuxKind::kAttitude
                                                              : AuxKind::kFgm;
      const AuxPacket p = kind == AuxKind::kSunPulse   ? AuxPacket(decoder_.sunPulse())
                          : kind == AuxKind::kAttitude ? AuxPacket(decoder_.attitude())
                                                       : AuxPacket(decoder_.fgm());
      std::visit(
          [&](const auto& x) {
            o.spacecraft = x.spacecraft;
            o.sequenceCount = x.header.sequenceCount;
            o.time = x.time;
          },
          p);
      auto [it, _] = aux_.try_emplace(o.apid, kind, trackerConfig_);
      releasedAux_.clear();
      r = it->second.push(p, releasedAux_);
      if (r == TrackResult::kTaken)
        releaseAux(o.apid, st.kind, it->second, out, &o, o.sequenceCount, o.time);
      break;
    }
  }
  if (r == TrackResult::kDuplicate || r == TrackResult::kLate) {
    o.reason = r == TrackResult::kDuplicate ? RejectReason::kDuplicate : RejectReason::kLate;
    ++counters_.rejected[static_cast<std::size_t>(o.reason)];
  }
  return o;
}

void TelemetryFrontEnd::countRejected(RejectReason reason) {
  ++counters_.packets;
  ++counters_.rejected[static_cast<std::size_t>(reason)];
}

// flush() and seek(): every science stream, then every aux stream, releases what it holds by the
// tracker call given, and the releases are counted as push() counts them.
template <class ScienceRelease, class AuxRelease>
void TelemetryFrontEnd::releaseEvery(std::vector<FrontEndItem>& out, ScienceRelease science,
                                     AuxRelease aux) {
  resolved_.clear();
  timeSteps_.clear();
  for (auto& [apid, t] : science_) {
    released_.clear();
    science(t, released_);
    releaseScience(apid, out, nullptr, 0, 0);
  }
  for (auto& [apid, t] : aux_) {
    releasedAux_.clear();
    aux(t);
    const auto entry = decoder_.apidMap().find(apid);
    releaseAux(apid, entry ? entry->kind : PacketKind::kSunPulse, t, out, nullptr, 0, 0);
  }
}

void TelemetryFrontEnd::flush(std::vector<FrontEndItem>& out) {
  releaseEvery(
      out, [](ScienceStreamTracker& t, std::vector<TrackedScience>& r) { t.flush(r); },
      [](AuxStreamTracker& t) { t.flush(); });
}

void TelemetryFrontEnd::seek(std::vector<FrontEndItem>& out) {
  releaseEvery(
      out, [](ScienceStreamTracker& t, std::vector<TrackedScience>& r) { t.seek(r); },
      [](AuxStreamTracker& t) { t.seek(); });
}

int TelemetryFrontEnd::endSegments(int spacecraft, std::vector<FrontEndItem>& out) {
  resolved_.clear();
  timeSteps_.clear();
  int ended = 0;
  for (auto& [apid, t] : science_) {
    const auto entry = decoder_.apidMap().find(apid);
    if (!entry || entry->spacecraft != spacecraft) continue;
    released_.clear();
    const bool open = t.segmentOpen() || t.held() > 0;
    t.endSegment(released_);
    releaseScience(apid, out, nullptr, 0, 0);
    ended += open ? 1 : 0;
  }
  return ended;
}

bool TelemetryFrontEnd::segmentOpen(int spacecraft) const {
  for (const auto& [apid, t] : science_) {
    const auto entry = decoder_.apidMap().find(apid);
    if (entry && entry->spacecraft == spacecraft && (t.segmentOpen() || t.held() > 0)) return true;
  }
  return false;
}

}  // namespace staff::telemetry
