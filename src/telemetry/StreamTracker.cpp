// Stream continuity per APID.
#include "telemetry/StreamTracker.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/Error.hpp"

namespace staff::telemetry {
namespace {

core::Tt2000Ns endTime(const SciencePacket& p) {
  return core::SampleClock(p.t0, core::sampleRateHz(p.rate)).timeNs(p.n);
}

bool inHistory(const std::deque<std::pair<std::uint16_t, core::Tt2000Ns>>& h, std::uint16_t seq,
               core::Tt2000Ns t) {
  return std::any_of(h.begin(), h.end(), [&](const auto& e) { return e.first == seq && e.second == t; });
}

void remember(std::deque<std::pair<std::uint16_t, core::Tt2000Ns>>& h, std::size_t cap,
              std::uint16_t seq, core::Tt2000Ns t) {
  h.emplace_back(seq, t);
  while (h.size() > cap) h.pop_front();
}

}  // namespace

void TrackerConfig::validate() const {
  if (reorderWindowPackets < 0 || reorderWindowPackets > 1024)
    throw core::ConfigError("tracker.reorder_window_packets", "must be 0..1024",
                            "use 8 (the default) or 0 to disable re-ordering");
  if (timeToleranceNs <= 0 || timeToleranceNs >= 1'000'000)
    throw core::ConfigError("tracker.time_tolerance_ns", "must be > 0 and below 1 ms (half an HBR sample)",
                            "use 100000 (100 us, the default)");
  if (duplicateHistory < 1 || duplicateHistory > 65536)
    throw core::ConfigError("tracker.duplicate_history", "must be 1..65536", "use 64 (the default)");
}

const char* segmentStartReasonName(SegmentStartReason r) {
  switch (r) {
    case SegmentStartReason::kFirst: return "first";
    case SegmentStartReason::kSequenceJump: return "sequence_jump";
    case SegmentStartReason::kTimeJump: return "time_jump";
    case SegmentStartReason::kRateChange: return "rate_change";
  }
  return "unknown";
}

ScienceStreamTracker::ScienceStreamTracker(const TrackerConfig& config) : config_(config) {
  config_.validate();
}

void ScienceStreamTracker::reset() {
  last_.reset();
  pending_.clear();
  history_.clear();
  stats_ = {};
}

bool ScienceStreamTracker::isDuplicate(std::uint16_t seq, core::Tt2000Ns t0) const {
  if (inHistory(history_, seq, t0)) return true;
  return std::any_of(pending_.begin(), pending_.end(),
                     [&](const SciencePacket& q) { return q.header.sequenceCount == seq && q.t0 == t0; });
}

TrackResult ScienceStreamTracker::push(const SciencePacket& p, std::vector<TrackedScience>& released) {
  if (isDuplicate(p.header.sequenceCount, p.t0)) {
    ++stats_.duplicates;
    return TrackResult::kDuplicate;
  }
  if (last_ && p.t0 < last_->expectedNext - config_.timeToleranceNs) {
    ++stats_.late;
    return TrackResult::kLate;
  }
  ++stats_.taken;
  auto at = std::upper_bound(pending_.begin(), pending_.end(), p.t0,
                             [](core::Tt2000Ns t, const SciencePacket& q) { return t < q.t0; });
  if (at != pending_.end()) ++stats_.reordered;  // it overtakes a held packet
  pending_.insert(at, p);
  drain(released);
  return TrackResult::kTaken;
}

void ScienceStreamTracker::drain(std::vector<TrackedScience>& out) {
  while (!pending_.empty()) {
    SciencePacket& front = pending_.front();
    const bool countFollows =
        last_ && front.header.sequenceCount == (last_->seq + 1) % kSequenceModulus;
    const bool windowFull = pending_.size() > static_cast<std::size_t>(config_.reorderWindowPackets);
    if (!last_ || countFollows || windowFull) {
      SciencePacket p = std::move(front);
      pending_.erase(pending_.begin());
      release(std::move(p), out);
    } else {
      break;
    }
  }
}

void ScienceStreamTracker::flush(std::vector<TrackedScience>& out) {
  while (!pending_.empty()) {
    SciencePacket p = std::move(pending_.front());
    pending_.erase(pending_.begin());
    release(std::move(p), out);
  }
}

void ScienceStreamTracker::release(SciencePacket&& p, std::vector<TrackedScience>& out) {
  TrackedScience t;
  std::optional<SegmentStart> start;
  if (!last_) {
    start = SegmentStart{SegmentStartReason::kFirst, 0, 0, std::nullopt, std::nullopt, p.rate};
  } else {
    const std::uint16_t expectedSeq = static_cast<std::uint16_t>((last_->seq + 1) % kSequenceModulus);
    const std::int64_t gapNs = p.t0 - last_->expectedNext;
    const bool timeFollows = std::llabs(gapNs) <= config_.timeToleranceNs;
    const bool seqFollows = p.header.sequenceCount == expectedSeq;
    const bool rateSame = p.rate == last_->rate;
    if (!(timeFollows && seqFollows && rateSame)) {
      SegmentStart s;
      s.reason = !rateSame ? SegmentStartReason::kRateChange
                           : (!seqFollows ? SegmentStartReason::kSequenceJump : SegmentStartReason::kTimeJump);
      s.gapNs = gapNs;
      s.previousRate = last_->rate;
      if (!seqFollows) {
        s.missingPackets = (p.header.sequenceCount - expectedSeq + kSequenceModulus) % kSequenceModulus;
      }
      if (timeFollows) {
        s.missingSamples = 0;
      } else if (rateSame && gapNs > 0) {
        const double fs = static_cast<double>(core::sampleRateHz(p.rate));
        s.missingSamples = std::llround(static_cast<double>(gapNs) * 1e-9 * fs);
      }
      start = s;
    }
  }
  if (start) {
    start->segment = last_ ? last_->segment + 1 : 1;
    ++stats_.segments;
    if (start->reason != SegmentStartReason::kFirst) ++stats_.gaps;
    if (start->missingSamples) stats_.missingSamples += static_cast<std::uint64_t>(*start->missingSamples);
  }
  Last next;
  next.seq = p.header.sequenceCount;
  next.t0 = p.t0;
  next.expectedNext = endTime(p);
  next.rate = p.rate;
  next.segment = start ? start->segment : last_->segment;
  const std::int64_t firstIndex = start ? 0 : last_->nextIndex;
  next.nextIndex = firstIndex + p.n;
  last_ = next;
  remember(history_, static_cast<std::size_t>(config_.duplicateHistory), p.header.sequenceCount, p.t0);

  t.segment = next.segment;
  t.firstIndexInSegment = firstIndex;
  t.start = start;
  t.packet = std::move(p);
  out.push_back(std::move(t));
}

AuxStreamTracker::AuxStreamTracker(const TrackerConfig& config) : config_(config) { config_.validate(); }

void AuxStreamTracker::reset() {
  lastTime_.reset();
  history_.clear();
  stats_ = {};
}

TrackResult AuxStreamTracker::push(std::uint16_t seq, core::Tt2000Ns time) {
  if (inHistory(history_, seq, time)) {
    ++stats_.duplicates;
    return TrackResult::kDuplicate;
  }
  if (lastTime_ && time <= *lastTime_) {
    ++stats_.late;
    return TrackResult::kLate;
  }
  ++stats_.taken;
  lastTime_ = time;
  remember(history_, static_cast<std::size_t>(config_.duplicateHistory), seq, time);
  return TrackResult::kTaken;
}

}  // namespace staff::telemetry
