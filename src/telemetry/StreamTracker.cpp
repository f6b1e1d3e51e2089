// Stream continuity per APID, with the time/count rule of ICD 8 v1.2.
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

// The longest time one science packet can span: n = 4096 at NBR (25 Hz).
constexpr core::Tt2000Ns kMaxPacketNs = 4096LL * 1'000'000'000 / 25;

std::uint16_t nextSeq(std::uint16_t seq) {
  return static_cast<std::uint16_t>((seq + 1) % kSequenceModulus);
}

// Counts from `from` to `to`, modulo 16384 (1: the next one, 0: the same).
int countsAhead(std::uint16_t from, std::uint16_t to) {
  return (static_cast<int>(to) - static_cast<int>(from) + kSequenceModulus) % kSequenceModulus;
}

// Behind `from` by at most `window` counts (0 included: the same count).
bool countBehind(std::uint16_t from, std::uint16_t to, int window) {
  const int d = countsAhead(from, to);
  return d == 0 || d >= kSequenceModulus - window;
}

bool inHistory(const std::deque<std::pair<std::uint16_t, core::Tt2000Ns>>& h, std::uint16_t seq,
               core::Tt2000Ns t) {
  return std::any_of(h.begin(), h.end(),
                     [&](const auto& e) { return e.first == seq && e.second == t; });
}

void remember(std::deque<std::pair<std::uint16_t, core::Tt2000Ns>>& h, std::size_t cap,
              std::uint16_t seq, core::Tt2000Ns t) {
  h.emplace_back(seq, t);
  while (h.size() > cap) h.pop_front();
}

void countRejection(TrackerStats& stats, TrackerEvents& events, std::uint16_t seq, core::Tt2000Ns t,
                    RejectReason reason) {
  if (reason == RejectReason::kLate)
    ++stats.late;
  else
    ++stats.timeOutliers;
  events.rejected.push_back({seq, t, reason});
}

// How far behind the position a straggler may be and still be rejected as late on arrival: the
// re-ordering window releases the packets after a missing count once reorderWindowPackets + 1 of
// them are held, so its straggler is then that far behind. Farther behind, a packet is judged by
// what follows it (it may be the first of a stream that goes on from there).
int stragglerWindow(const TrackerConfig& c) {
  return c.reorderWindowPackets + 1;
}

}  // namespace

void TrackerConfig::validate() const {
  if (reorderWindowPackets < 0 || reorderWindowPackets > 1024)
    throw core::ConfigError("tracker.reorder_window_packets", "must be 0..1024",
                            "use 8 (the default) or 0 to disable re-ordering");
  if (timeToleranceNs <= 0 || timeToleranceNs >= 1'000'000)
    throw core::ConfigError("tracker.time_tolerance_ns",
                            "must be > 0 and below 1 ms (half an HBR sample)",
                            "use 100000 (100 us, the default)");
  if (duplicateHistory < 1 || duplicateHistory > 65536)
    throw core::ConfigError("tracker.duplicate_history", "must be 1..65536",
                            "use 64 (the default)");
  if (timeStepConfirmPackets < 0 || timeStepConfirmPackets > 64)
    throw core::ConfigError(
        "tracker.time_step_confirm_packets", "must be 0..64",
        "use 2 (the default: a time step needs the candidate and 2 packets following on "
        "from it); 0 applies every time change at once");
}

const char* segmentStartReasonName(SegmentStartReason r) {
  switch (r) {
    case SegmentStartReason::kFirst:
      return "first";
    case SegmentStartReason::kSequenceJump:
      return "sequence_jump";
    case SegmentStartReason::kTimeJump:
      return "time_jump";
    case SegmentStartReason::kRateChange:
      return "rate_change";
    case SegmentStartReason::kAfterIdle:
      return "after_idle_flush";
    case SegmentStartReason::kSeek:
      return "seek";
  }
  return "unknown";
}

ScienceStreamTracker::ScienceStreamTracker(const TrackerConfig& config) : config_(config) {
  config_.validate();
}

void ScienceStreamTracker::reset() {
  last_.reset();
  pos_ = {};
  pending_.clear();
  chain_.clear();
  history_.clear();
  stats_ = {};
  events_ = {};
  segmentEnded_ = false;
}

std::uint16_t ScienceStreamTracker::ahead(std::uint16_t seq) const {
  return static_cast<std::uint16_t>(countsAhead(pos_.seq, seq));
}

bool ScienceStreamTracker::isDuplicate(std::uint16_t seq, core::Tt2000Ns t0) const {
  if (inHistory(history_, seq, t0)) return true;
  const auto same = [&](const SciencePacket& q) {
    return q.header.sequenceCount == seq && q.t0 == t0;
  };
  return std::any_of(pending_.begin(), pending_.end(), same) ||
         std::any_of(chain_.begin(), chain_.end(), same);
}

ScienceStreamTracker::Fit ScienceStreamTracker::fit(const SciencePacket& p) const {
  const int d = ahead(p.header.sequenceCount);
  const std::int64_t gap = p.t0 - pos_.expectedNext;
  const std::int64_t tol = config_.timeToleranceNs;
  if (d == 1) return std::llabs(gap) <= tol ? Fit::kFollows : Fit::kNone;
  if (countBehind(pos_.seq, p.header.sequenceCount, stragglerWindow(config_)))
    return gap < -tol ? Fit::kStraggler : Fit::kNone;
  // A sequence jump is a loss (ICD 8: a gap) when its time is where the skipped packets, as long as
  // the last one, would have put it: count and time agree, each skipped packet within the
  // tolerance. Across a rate change the lost packets' lengths are unknown: any time they could span
  // (4096 samples at 25 Hz at most, each) fits; the missing samples of such a gap are unknown
  // anyway.
  const std::int64_t skipped = d - 1;
  if (p.rate != pos_.rate)
    return gap >= -tol && gap <= skipped * kMaxPacketNs + tol ? Fit::kJump : Fit::kNone;
  return std::llabs(gap - skipped * pos_.lengthNs) <= (skipped + 1) * tol ? Fit::kJump : Fit::kNone;
}

void ScienceStreamTracker::reject(const SciencePacket& p) {
  // A packet behind the position in count and time is late; any other did not fit the time base.
  const int d = ahead(p.header.sequenceCount);
  const bool behind =
      (d == 0 || d > kSequenceModulus / 2) && p.t0 < pos_.expectedNext - config_.timeToleranceNs;
  countRejection(stats_, events_, p.header.sequenceCount, p.t0,
                 behind ? RejectReason::kLate : RejectReason::kTimeOutlier);
}

template <class Pred>
void ScienceStreamTracker::rejectPendingIf(const Pred& pred) {
  std::erase_if(pending_, [&](const SciencePacket& q) {
    if (!pred(q)) return false;
    reject(q);
    return true;
  });
}

void ScienceStreamTracker::rejectChain(const SciencePacket* refuter) {
  // The chain's packets that took the counts right after the position, before the refuter's count,
  // are as if they had not come (lost): the position moves over their counts, each as long as the
  // last packet released (nothing of theirs is trusted), so that the packet after them, following
  // on from the old time base, fits as a loss (a gap of their samples).
  bool advance = true;
  for (const SciencePacket& c : chain_) {
    reject(c);
    const auto seq = c.header.sequenceCount;
    advance = advance && ahead(seq) == 1 &&
              (refuter == nullptr || ahead(refuter->header.sequenceCount) > 1) &&
              std::none_of(pending_.begin(), pending_.end(),
                           [&](const SciencePacket& q) { return q.header.sequenceCount == seq; });
    if (advance) {
      pos_.seq = c.header.sequenceCount;
      pos_.expectedNext += pos_.lengthNs;
    }
  }
  chain_.clear();
}

void ScienceStreamTracker::confirmChain(std::vector<TrackedScience>& out) {
  drain(true, out);  // what the old time base still held comes first
  bool first = true;
  for (SciencePacket& c : chain_) {
    release(std::move(c), first, out);
    first = false;
  }
  chain_.clear();
  ++stats_.timeSteps;
  ++events_.timeSteps;
}

TrackResult ScienceStreamTracker::push(const SciencePacket& p,
                                       std::vector<TrackedScience>& released) {
  events_ = {};
  if (isDuplicate(p.header.sequenceCount, p.t0)) {
    ++stats_.duplicates;
    return TrackResult::kDuplicate;
  }
  if (!last_) {
    release(SciencePacket(p), false, released);
    return TrackResult::kTaken;
  }
  const auto n = static_cast<std::size_t>(config_.timeStepConfirmPackets);
  if (!chain_.empty()) {
    const SciencePacket& tail = chain_.back();
    if (p.header.sequenceCount == nextSeq(tail.header.sequenceCount) &&
        std::llabs(p.t0 - endTime(tail)) <= config_.timeToleranceNs) {
      chain_.push_back(p);
      if (chain_.size() > n) confirmChain(released);
      return TrackResult::kTaken;
    }
  }
  Fit f = fit(p);
  if (f == Fit::kStraggler) {
    ++stats_.late;
    return TrackResult::kLate;
  }
  if (!chain_.empty()) {
    rejectChain(&p);  // p came and did not follow on from the candidate
    f = fit(p);
  }
  if (f == Fit::kNone) {
    chain_.push_back(p);  // a time candidate
    if (chain_.size() > n) confirmChain(released);
    return TrackResult::kTaken;
  }
  insertPending(p);
  drain(false, released);
  return TrackResult::kTaken;
}

void ScienceStreamTracker::insertPending(const SciencePacket& p) {
  const int d = ahead(p.header.sequenceCount);
  const int window = config_.reorderWindowPackets + 1;
  if (std::any_of(pending_.begin(), pending_.end(), [&](const SciencePacket& q) {
        const int dq = ahead(q.header.sequenceCount);
        return dq > d && dq - d <= window;
      }))
    ++stats_.reordered;  // it overtakes a held packet
  pending_.push_back(p);
}

void ScienceStreamTracker::drain(bool force, std::vector<TrackedScience>& out) {
  while (!pending_.empty()) {
    // Held packets whose count the position has reached lost their place.
    rejectPendingIf([&](const SciencePacket& q) { return ahead(q.header.sequenceCount) == 0; });
    if (pending_.empty()) break;
    // The held packets nearest in count after the position (rivals for one count: the first that
    // fits is released, the others are rejected when it is).
    int nearest = kSequenceModulus;
    for (const auto& q : pending_) nearest = std::min<int>(nearest, ahead(q.header.sequenceCount));
    const bool windowFull =
        pending_.size() > static_cast<std::size_t>(config_.reorderWindowPackets);
    if (nearest != 1 && !windowFull && !force) break;
    auto at = pending_.end();
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (ahead(it->header.sequenceCount) != nearest) continue;
      const Fit f = fit(*it);
      if (f == Fit::kFollows || f == Fit::kJump) {
        at = it;
        break;
      }
    }
    if (at == pending_.end()) {
      // None of them fits the position any longer (it moved since they came): outliers.
      rejectPendingIf(
          [&](const SciencePacket& q) { return ahead(q.header.sequenceCount) == nearest; });
      continue;
    }
    SciencePacket p = std::move(*at);
    pending_.erase(at);
    release(std::move(p), false, out);
  }
}

void ScienceStreamTracker::flush(std::vector<TrackedScience>& out) {
  events_ = {};
  if (!chain_.empty()) rejectChain(nullptr);  // not confirmed: never decides the time base alone
  drain(true, out);
}

void ScienceStreamTracker::endSegment(std::vector<TrackedScience>& out) {
  flush(out);
  if (last_) segmentEnded_ = true;
}

void ScienceStreamTracker::seek(std::vector<TrackedScience>& out) {
  flush(out);
  if (!last_) return;  // nothing released yet: the next packet is the first
  segmentBase_ = last_->segment;
  seekPending_ = true;
  last_.reset();
  pos_ = {};
  history_.clear();
  segmentEnded_ = false;
}

void ScienceStreamTracker::release(SciencePacket&& p, bool timeStep,
                                   std::vector<TrackedScience>& out) {
  TrackedScience t;
  std::optional<SegmentStart> start;
  if (!last_) {
    start = SegmentStart{seekPending_ ? SegmentStartReason::kSeek : SegmentStartReason::kFirst,
                         0,
                         0,
                         std::nullopt,
                         std::nullopt,
                         p.rate,
                         false};
  } else {
    const std::uint16_t expectedSeq = nextSeq(last_->seq);
    const std::int64_t gapNs = p.t0 - last_->expectedNext;
    const bool timeFollows = std::llabs(gapNs) <= config_.timeToleranceNs;
    const bool seqFollows = p.header.sequenceCount == expectedSeq;
    const bool rateSame = p.rate == last_->rate;
    if (timeStep || !(timeFollows && seqFollows && rateSame)) {
      SegmentStart s;
      s.reason = !rateSame ? SegmentStartReason::kRateChange
                           : (!seqFollows ? SegmentStartReason::kSequenceJump
                                          : SegmentStartReason::kTimeJump);
      s.gapNs = gapNs;
      s.previousRate = last_->rate;
      s.timeStep = timeStep;
      if (!seqFollows) s.missingPackets = countsAhead(expectedSeq, p.header.sequenceCount);
      if (timeStep) {
        // The clock changed: with the count following on nothing is missing; after a jump the
        // samples of the lost packets cannot be told from the time.
        if (seqFollows) s.missingSamples = 0;
      } else if (timeFollows) {
        s.missingSamples = 0;
      } else if (rateSame && gapNs > 0) {
        const double fs = static_cast<double>(core::sampleRateHz(p.rate));
        s.missingSamples = std::llround(static_cast<double>(gapNs) * 1e-9 * fs);
      }
      start = s;
    } else if (segmentEnded_) {
      // Counts and time follow on, but the daemon ended the segment when the stream went silent.
      start = SegmentStart{
          SegmentStartReason::kAfterIdle, 0, gapNs, 0, std::nullopt, last_->rate, false};
    }
  }
  segmentEnded_ = false;
  seekPending_ = false;
  if (start) {
    start->segment = last_ ? last_->segment + 1 : segmentBase_ + 1;
    ++stats_.segments;
    if (start->reason != SegmentStartReason::kFirst &&
        start->reason != SegmentStartReason::kAfterIdle &&
        start->reason != SegmentStartReason::kSeek)
      ++stats_.gaps;
    if (start->missingSamples)
      stats_.missingSamples += static_cast<std::uint64_t>(*start->missingSamples);
  }
  ++stats_.taken;
  Last next;
  next.seq = p.header.sequenceCount;
  next.t0 = p.t0;
  next.expectedNext = endTime(p);
  next.rate = p.rate;
  next.segment = start ? start->segment : last_->segment;
  const std::int64_t firstIndex = start ? 0 : last_->nextIndex;
  next.nextIndex = firstIndex + p.n;
  last_ = next;
  pos_ = {next.seq, next.expectedNext, next.expectedNext - next.t0, next.rate};
  remember(history_, static_cast<std::size_t>(config_.duplicateHistory), p.header.sequenceCount,
           p.t0);

  t.segment = next.segment;
  t.firstIndexInSegment = firstIndex;
  t.start = start;
  t.packet = std::move(p);
  out.push_back(std::move(t));

  // Held packets with the count just released (same count, another time) lost their place.
  rejectPendingIf([&](const SciencePacket& q) { return q.header.sequenceCount == next.seq; });
}

AuxStreamTracker::AuxStreamTracker(AuxKind kind, const TrackerConfig& config)
    : kind_(kind), config_(config) {
  config_.validate();
}

void AuxStreamTracker::reset() {
  last_.reset();
  chain_.clear();
  history_.clear();
  stats_ = {};
  events_ = {};
}

void AuxStreamTracker::seek() {
  flush();
  last_.reset();
  chain_.clear();
  history_.clear();
}

AuxStreamTracker::Key AuxStreamTracker::keyOf(const AuxPacket& p) {
  if (const auto* s = std::get_if<SunPulsePacket>(&p))
    return {s->header.sequenceCount, s->time, s->spinPeriodUs};
  if (const auto* f = std::get_if<FgmPacket>(&p))
    return {f->header.sequenceCount, f->time, f->periodUs,
            static_cast<core::Tt2000Ns>(f->n) * f->periodUs * 1000};
  const auto& a = std::get<AttitudePacket>(p);
  return {a.header.sequenceCount, a.time, 0, 0};
}

bool AuxStreamTracker::fits(const Key& from, const Key& p) const {
  const core::Tt2000Ns gap = p.time - from.time;
  if (gap <= 0) return false;
  if (kind_ == AuxKind::kAttitude) return true;  // valid-from times: no cadence, only order
  if (kind_ == AuxKind::kFgm) {
    const std::int64_t d = countsAhead(from.seq, p.seq);
    const std::int64_t late = gap - from.lengthNs;  // against the end of `from`
    const std::int64_t tol = config_.timeToleranceNs;
    if (d < 1 || d > kSequenceModulus / 2) return false;
    if (p.periodUs != from.periodUs)
      return late >= -tol && late <= (d - 1) * kMaxFgmPacketNs + d * tol;
    return std::llabs(late - (d - 1) * from.lengthNs) <= d * tol;
  }
  if (gap > kMaxPulseGapNs) return false;
  // A whole number of spins by the reported periods, as the spin model judges (docs/frames.md).
  const double lo = 1e-6 * std::min(from.periodUs, p.periodUs),
               hi = 1e-6 * std::max(from.periodUs, p.periodUs);
  const double mean = 0.5 * (lo + hi);
  if (!(mean > 0.0)) return false;
  const double g = static_cast<double>(gap) * 1e-9;
  const double turns = std::round(g / mean);
  if (turns < 1.0) return false;
  const double residual = g - std::clamp(g, turns * lo, turns * hi);
  return std::abs(residual) <= kPulseToleranceTurns * mean + turns * 1e-6;
}

void AuxStreamTracker::rejectChain() {
  for (const AuxPacket& p : chain_) {
    const Key k = keyOf(p);
    const int d = countsAhead(last_->seq, k.seq);
    const bool behind = (d == 0 || d > kSequenceModulus / 2) && k.time <= last_->time;
    countRejection(stats_, events_, k.seq, k.time,
                   behind ? RejectReason::kLate : RejectReason::kTimeOutlier);
  }
  chain_.clear();
}

void AuxStreamTracker::release(const AuxPacket& p, std::vector<AuxPacket>& out) {
  const Key k = keyOf(p);
  last_ = k;
  remember(history_, static_cast<std::size_t>(config_.duplicateHistory), k.seq, k.time);
  ++stats_.taken;
  out.push_back(p);
}

TrackResult AuxStreamTracker::push(const AuxPacket& p, std::vector<AuxPacket>& released) {
  events_ = {};
  const Key k = keyOf(p);
  if (inHistory(history_, k.seq, k.time) ||
      std::any_of(chain_.begin(), chain_.end(), [&](const AuxPacket& q) {
        const Key c = keyOf(q);
        return c.seq == k.seq && c.time == k.time;
      })) {
    ++stats_.duplicates;
    return TrackResult::kDuplicate;
  }
  if (!last_) {
    release(p, released);
    return TrackResult::kTaken;
  }
  const auto n = static_cast<std::size_t>(config_.timeStepConfirmPackets);
  auto grow = [&] {
    chain_.push_back(p);
    if (chain_.size() > n) {
      for (const AuxPacket& c : chain_) release(c, released);
      chain_.clear();
      ++stats_.timeSteps;
      ++events_.timeSteps;
    }
    return TrackResult::kTaken;
  };
  if (!chain_.empty()) {
    const Key tail = keyOf(chain_.back());
    if (k.seq == nextSeq(tail.seq) && fits(tail, k)) return grow();
  }
  const bool behind = countBehind(last_->seq, k.seq, stragglerWindow(config_));
  if (behind && k.time <= last_->time) {
    ++stats_.late;
    return TrackResult::kLate;
  }
  const bool fitsPosition = !behind && fits(*last_, k);
  if (!chain_.empty()) rejectChain();  // p came and did not follow on from the candidate
  if (!fitsPosition) return grow();    // a time candidate
  release(p, released);
  return TrackResult::kTaken;
}

void AuxStreamTracker::flush() {
  events_ = {};
  if (!chain_.empty()) rejectChain();
}

}  // namespace staff::telemetry
