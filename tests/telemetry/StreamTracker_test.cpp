// Tests of telemetry/StreamTracker (ICD 8): segments, gaps with missing samples, duplicates, late
// packets, the bounded reorder window, and the time/count rule of ICD 8 v1.2 (time candidates,
// time outliers, confirmed time steps) for science, sun-pulse and attitude streams.
#include "telemetry/StreamTracker.hpp"

#include <gtest/gtest.h>

#include "core/Error.hpp"

namespace staff::telemetry {
namespace {

constexpr std::int64_t kNbrNs = 40'000'000;      // 25 Hz
constexpr std::int64_t kPacketNs = 25 * kNbrNs;  // one NBR packet of 25 samples: 1 s
constexpr std::int64_t kHourNs = 3'600'000'000'000;

SciencePacket pkt(int seq, core::Tt2000Ns t0, int n = 25, BitRate rate = BitRate::kNbr) {
  SciencePacket p;
  p.header.apid = 0x101;
  p.header.sequenceCount = static_cast<std::uint16_t>(seq % kSequenceModulus);
  p.t0 = t0;
  p.n = static_cast<std::uint16_t>(n);
  p.rate = rate;
  p.spacecraft = 1;
  return p;
}

// Packet i of a clean 1-s NBR stream starting at `t0`.
SciencePacket clean(int i, core::Tt2000Ns t0 = 0) {
  return pkt(i, t0 + i * kPacketNs);
}

std::vector<int> counts(const std::vector<TrackedScience>& out) {
  std::vector<int> c;
  for (const auto& t : out) c.push_back(t.packet.header.sequenceCount);
  return c;
}

std::vector<int> range(int from, int to) {  // [from, to)
  std::vector<int> v;
  for (int i = from; i < to; ++i) v.push_back(i);
  return v;
}

TEST(StreamTracker, ContiguousPacketsFormOneSegment) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(t.push(pkt(i, i * 25 * kNbrNs), out), TrackResult::kTaken);
  ASSERT_EQ(out.size(), 5u);
  ASSERT_TRUE(out[0].start.has_value());
  EXPECT_EQ(out[0].start->reason, SegmentStartReason::kFirst);
  for (int i = 1; i < 5; ++i) {
    EXPECT_FALSE(out[i].start.has_value());
    EXPECT_EQ(out[i].segment, 1u);
    EXPECT_EQ(out[i].firstIndexInSegment, 25 * i);
  }
}

TEST(StreamTracker, TimeWithinToleranceContinuesBeyondItIsACandidate) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  t.push(pkt(0, 0), out);
  t.push(pkt(1, 25 * kNbrNs + 99'000), out);                 // 99 us late: within 100 us
  const core::Tt2000Ns t2 = 50 * kNbrNs + 99'000 + 101'000;  // 101 us late relative to the previous
  t.push(pkt(2, t2), out);
  ASSERT_EQ(out.size(), 2u);  // packet 2 is a time candidate: held
  EXPECT_FALSE(out[1].start.has_value());
  EXPECT_EQ(t.held(), 1u);
  // Two packets follow on from it: the time base really changed (by 0.1 ms).
  t.push(pkt(3, t2 + kPacketNs), out);
  EXPECT_EQ(out.size(), 2u);
  t.push(pkt(4, t2 + 2 * kPacketNs), out);
  ASSERT_EQ(out.size(), 5u);
  ASSERT_TRUE(out[2].start.has_value());
  EXPECT_EQ(out[2].start->reason, SegmentStartReason::kTimeJump);
  EXPECT_TRUE(out[2].start->timeStep);
  EXPECT_EQ(out[2].start->missingSamples, 0);  // the count followed on: nothing is missing
  EXPECT_FALSE(out[3].start.has_value());
  EXPECT_EQ(t.stats().timeSteps, 1u);
  EXPECT_EQ(t.events().timeSteps, 1);
  EXPECT_EQ(t.held(), 0u);
}

TEST(StreamTracker, SequenceJumpReportsMissingSamplesAfterTheWindow) {
  TrackerConfig cfg;
  cfg.reorderWindowPackets = 2;
  ScienceStreamTracker t(cfg);
  std::vector<TrackedScience> out;
  t.push(pkt(0, 0), out);
  // Packets 1 and 2 are lost; 3, 4, 5 arrive. The first two are held, the third opens the window.
  t.push(pkt(3, 75 * kNbrNs), out);
  t.push(pkt(4, 100 * kNbrNs), out);
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(t.held(), 2u);
  t.push(pkt(5, 125 * kNbrNs), out);
  ASSERT_EQ(out.size(), 4u);
  ASSERT_TRUE(out[1].start.has_value());
  EXPECT_EQ(out[1].start->reason, SegmentStartReason::kSequenceJump);
  EXPECT_FALSE(out[1].start->timeStep);
  EXPECT_EQ(out[1].start->missingPackets, 2);
  EXPECT_EQ(out[1].start->missingSamples, 50);
  EXPECT_EQ(out[1].segment, 2u);
  EXPECT_EQ(out[1].firstIndexInSegment, 0);
  EXPECT_EQ(t.stats().missingSamples, 50u);
}

TEST(StreamTracker, ReorderedPacketsComeOutInOrder) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  t.push(pkt(0, 0), out);
  t.push(pkt(2, 50 * kNbrNs), out);  // overtook packet 1
  t.push(pkt(3, 75 * kNbrNs), out);
  EXPECT_EQ(out.size(), 1u);
  t.push(pkt(1, 25 * kNbrNs), out);
  ASSERT_EQ(out.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(out[i].packet.header.sequenceCount, i);
  for (int i = 1; i < 4; ++i) EXPECT_FALSE(out[i].start.has_value());
  EXPECT_EQ(t.stats().reordered, 1u);
  EXPECT_EQ(t.stats().segments, 1u);
}

TEST(StreamTracker, DuplicatesAreDroppedLatePacketsCounted) {
  TrackerConfig cfg;
  cfg.reorderWindowPackets = 1;
  ScienceStreamTracker t(cfg);
  std::vector<TrackedScience> out;
  t.push(pkt(0, 0), out);
  t.push(pkt(1, 25 * kNbrNs), out);
  EXPECT_EQ(t.push(pkt(1, 25 * kNbrNs), out), TrackResult::kDuplicate);  // released already
  t.push(pkt(3, 75 * kNbrNs), out);                                      // held
  EXPECT_EQ(t.push(pkt(3, 75 * kNbrNs), out), TrackResult::kDuplicate);  // held already
  t.push(pkt(4, 100 * kNbrNs), out);                                     // window full: 3 released
  EXPECT_EQ(t.push(pkt(2, 50 * kNbrNs), out), TrackResult::kLate);       // its place has passed
  EXPECT_EQ(t.stats().duplicates, 2u);
  EXPECT_EQ(t.stats().late, 1u);
  // Same time as packet 1, a count 5 ahead: neither a duplicate (ICD 8 needs count and time) nor a
  // straggler (its count is ahead): a time candidate, rejected once the next packet follows on
  // from the stream instead.
  EXPECT_EQ(t.push(pkt(9, 25 * kNbrNs), out), TrackResult::kTaken);
  EXPECT_EQ(t.held(), 1u);
  EXPECT_EQ(t.push(pkt(5, 125 * kNbrNs), out), TrackResult::kTaken);
  ASSERT_EQ(t.events().rejected.size(), 1u);
  EXPECT_EQ(t.events().rejected[0].sequenceCount, 9);
  EXPECT_EQ(t.events().rejected[0].reason, RejectReason::kTimeOutlier);
  EXPECT_EQ(counts(out), (std::vector<int>{0, 1, 3, 4, 5}));
  EXPECT_FALSE(out.back().start.has_value());
}

TEST(StreamTracker, RateChangeStartsASegmentAtOnce) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  t.push(pkt(0, 0), out);
  t.push(pkt(1, 25 * kNbrNs, 450, BitRate::kHbr), out);
  ASSERT_EQ(out.size(), 2u);
  ASSERT_TRUE(out[1].start.has_value());
  EXPECT_EQ(out[1].start->reason, SegmentStartReason::kRateChange);
  EXPECT_EQ(out[1].start->previousRate, BitRate::kNbr);
  EXPECT_EQ(out[1].start->missingSamples, 0);
  // HBR packet of 450 samples lasts exactly one second.
  t.push(pkt(2, 25 * kNbrNs + 1'000'000'000, 450, BitRate::kHbr), out);
  EXPECT_FALSE(out[2].start.has_value());
}

TEST(StreamTracker, SequenceCountWrapsModulo16384) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  t.push(pkt(16383, 0), out);
  t.push(pkt(0, 25 * kNbrNs), out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FALSE(out[1].start.has_value());
}

TEST(StreamTracker, FlushReleasesHeldPackets) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  t.push(pkt(0, 0), out);
  t.push(pkt(5, 125 * kNbrNs), out);
  EXPECT_EQ(t.held(), 1u);
  t.flush(out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].start->missingSamples, 100);
  EXPECT_EQ(out[1].start->missingPackets, 4);
}

// A replay seek (staffd's control socket): the stream starts afresh, so packets from earlier
// (already taken: they would be duplicates or late) or from later open a new segment, numbered on,
// reason kSeek, not counted as a gap; a seek before anything was released changes nothing.
TEST(StreamTracker, ASeekOpensASegmentAtAnEarlierOrLaterPlace) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  t.seek(out);
  t.push(clean(0), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].start->reason, SegmentStartReason::kFirst);
  t.push(clean(1), out);
  t.push(clean(3), out);  // held: count 2 missing
  t.seek(out);            // releases it (a segment of its own: the jump)
  EXPECT_EQ(counts(out), (std::vector<int>{0, 1, 3}));
  t.push(clean(1), out);  // back: the same packet again is no duplicate after a seek
  ASSERT_EQ(out.size(), 4u);
  ASSERT_TRUE(out[3].start.has_value());
  EXPECT_EQ(out[3].start->reason, SegmentStartReason::kSeek);
  EXPECT_EQ(out[3].segment, 3u);
  EXPECT_EQ(out[3].firstIndexInSegment, 0);
  EXPECT_FALSE(out[3].start->missingSamples.has_value());
  t.push(clean(2), out);  // follows on in the new segment
  EXPECT_FALSE(out[4].start.has_value());
  EXPECT_EQ(out[4].segment, 3u);
  t.seek(out);
  t.push(clean(100), out);  // forward
  EXPECT_EQ(out[5].start->reason, SegmentStartReason::kSeek);
  EXPECT_EQ(out[5].segment, 4u);
  EXPECT_EQ(t.stats().gaps, 1u);  // the jump at count 3 only
  EXPECT_EQ(t.stats().duplicates, 0u);
  EXPECT_STREQ(segmentStartReasonName(SegmentStartReason::kSeek), "seek");
}

// The daemon's idle flush (tracker.idle_flush_s): held packets are released, the segment is over,
// and the next packet opens a new one even though counts and time follow on.
TEST(StreamTracker, EndSegmentReleasesHeldPacketsAndTheNextPacketOpensASegment) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  EXPECT_FALSE(t.segmentOpen());
  t.endSegment(out);  // nothing released yet: nothing to end
  EXPECT_TRUE(out.empty());
  t.push(clean(0), out);
  t.push(clean(2), out);  // held: count 1 missing
  EXPECT_TRUE(t.segmentOpen());
  t.endSegment(out);
  EXPECT_FALSE(t.segmentOpen());
  EXPECT_EQ(counts(out), (std::vector<int>{0, 2}));
  t.push(clean(3), out);  // follows on from 2
  ASSERT_EQ(out.size(), 3u);
  ASSERT_TRUE(out[2].start.has_value());
  EXPECT_EQ(out[2].start->reason, SegmentStartReason::kAfterIdle);
  EXPECT_EQ(out[2].start->missingSamples, 0);
  EXPECT_EQ(out[2].segment, 3u);
  EXPECT_EQ(out[2].firstIndexInSegment, 0);
  EXPECT_STREQ(segmentStartReasonName(SegmentStartReason::kAfterIdle), "after_idle_flush");
  EXPECT_TRUE(t.segmentOpen());
  t.push(clean(4), out);  // the new segment goes on
  EXPECT_FALSE(out[3].start.has_value());
  EXPECT_EQ(t.stats().gaps, 1u);  // the jump at count 2 only: the idle resumption is not a gap
  // The next pass: counts and time jump; still a sequence jump with its missing samples.
  t.endSegment(out);
  t.push(clean(10), out);  // held: the counts 5..9 may still come
  t.flush(out);            // the hold timeout
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(out[4].start->reason, SegmentStartReason::kSequenceJump);
  EXPECT_EQ(out[4].start->missingSamples, 125);
}

TEST(StreamTracker, InvalidConfigRejected) {
  TrackerConfig cfg;
  cfg.timeToleranceNs = 0;
  EXPECT_THROW(cfg.validate(), core::ConfigError);
  cfg = {};
  cfg.reorderWindowPackets = -1;
  EXPECT_THROW(ScienceStreamTracker{cfg}, core::ConfigError);
  for (int bad : {-1, 65}) {
    cfg = {};
    cfg.timeStepConfirmPackets = bad;
    try {
      cfg.validate();
      ADD_FAILURE() << bad << " accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("tracker.time_step_confirm_packets"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("use 2"), std::string::npos) << e.what();
    }
  }
  cfg = {};
  cfg.timeStepConfirmPackets = 0;
  EXPECT_NO_THROW(cfg.validate());
  cfg.timeStepConfirmPackets = 64;
  EXPECT_NO_THROW(cfg.validate());
}

// ICD 8 v1.2, the attack: 30 packets, one with the next count and a time 1 h ahead (or 3 h
// back), then the stream goes on from the old time base. The outlier took count 30 (a corrupt
// packet: its genuine counterpart never comes), so the stream goes on as if it had been lost.
void expectOutlierRejected(std::int64_t offsetNs) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 30; ++i) t.push(clean(i), out);
  EXPECT_EQ(t.push(pkt(30, clean(30).t0 + offsetNs), out), TrackResult::kTaken);
  EXPECT_EQ(out.size(), 30u);  // held, not applied
  EXPECT_EQ(t.held(), 1u);
  for (int i = 31; i < 120; ++i) EXPECT_EQ(t.push(clean(i), out), TrackResult::kTaken) << i;
  t.flush(out);
  std::vector<int> expected = range(0, 30);
  for (int i = 31; i < 120; ++i) expected.push_back(i);
  EXPECT_EQ(counts(out), expected);
  EXPECT_EQ(t.stats().timeOutliers, 1u);
  EXPECT_EQ(t.stats().late, 0u);
  EXPECT_EQ(t.stats().timeSteps, 0u);
  // Packet 31 opens a segment as after a loss of packet 30: one packet, its 25 samples.
  ASSERT_TRUE(out[30].start.has_value());
  EXPECT_EQ(out[30].start->reason, SegmentStartReason::kSequenceJump);
  EXPECT_EQ(out[30].start->missingPackets, 1);
  EXPECT_EQ(out[30].start->missingSamples, 25);
  EXPECT_EQ(t.stats().missingSamples, 25u);  // not the hour the outlier claimed
  EXPECT_EQ(t.stats().segments, 2u);
}

TEST(StreamTracker, OutlierForwardIsRejectedAndTheStreamGoesOn) {
  expectOutlierRejected(kHourNs);
}
TEST(StreamTracker, OutlierBackwardIsRejectedAndTheStreamGoesOn) {
  expectOutlierRejected(-3 * kHourNs);
}

TEST(StreamTracker, OutlierAtCucCoarseMaxIsRejected) {
  // CUC coarse 0xFFFFFFFF: the last second of the CUC range (2094).
  const core::Tt2000Ns far = core::cucToTt2000({0xFFFFFFFF, 0});
  expectOutlierRejected(far - clean(30).t0);
}

TEST(StreamTracker, ForgedPacketBeforeTheGenuineOneLosesToIt) {
  // Forged on an open input: count 30 with another time, then the genuine packet 30 (a rival).
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 30; ++i) t.push(clean(i), out);
  t.push(pkt(30, clean(30).t0 + kHourNs), out);
  for (int i = 30; i < 40; ++i) t.push(clean(i), out);
  EXPECT_EQ(counts(out), range(0, 40));
  EXPECT_EQ(t.stats().segments, 1u);  // no gap at all
  EXPECT_EQ(t.stats().timeOutliers, 1u);
  EXPECT_EQ(t.stats().missingSamples, 0u);
}

TEST(StreamTracker, ClockStepForwardIsConfirmedByTheNextPackets) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 10; ++i) t.push(clean(i), out);
  for (int i = 10; i < 20; ++i) t.push(clean(i, kHourNs), out);  // the on-board clock stepped +1 h
  EXPECT_EQ(counts(out), range(0, 20));
  ASSERT_TRUE(out[10].start.has_value());
  EXPECT_EQ(out[10].start->reason, SegmentStartReason::kTimeJump);
  EXPECT_TRUE(out[10].start->timeStep);
  EXPECT_EQ(out[10].start->gapNs, kHourNs);
  EXPECT_EQ(out[10].start->missingSamples, 0);
  EXPECT_EQ(out[10].firstIndexInSegment, 0);
  EXPECT_FALSE(out[11].start.has_value());
  EXPECT_EQ(t.stats().timeSteps, 1u);
  EXPECT_EQ(t.stats().missingSamples, 0u);
  EXPECT_EQ(t.stats().late + t.stats().timeOutliers, 0u);
}

TEST(StreamTracker, ClockResetBackIsConfirmedNoPacketIsLate) {
  // The clock reset: counts follow on, the time goes 3 h back; 70 packets after it.
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 30; ++i) t.push(clean(i), out);
  for (int i = 30; i < 100; ++i)
    EXPECT_EQ(t.push(clean(i, -3 * kHourNs), out), TrackResult::kTaken) << i;
  t.flush(out);
  EXPECT_EQ(counts(out), range(0, 100));
  EXPECT_EQ(t.stats().late, 0u);
  EXPECT_EQ(t.stats().timeSteps, 1u);
  ASSERT_TRUE(out[30].start.has_value());
  EXPECT_EQ(out[30].start->reason, SegmentStartReason::kTimeJump);
  EXPECT_EQ(out[30].start->gapNs, -3 * kHourNs);
}

TEST(StreamTracker, ConsecutiveOutliersAreAllRejected) {
  // Two corrupt packets that agree with each other, then the stream from the old time base.
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 10; ++i) t.push(clean(i), out);
  t.push(clean(10, kHourNs), out);
  t.push(clean(11, kHourNs), out);
  for (int i = 12; i < 20; ++i) t.push(clean(i), out);
  std::vector<int> expected = range(0, 10);
  for (int i = 12; i < 20; ++i) expected.push_back(i);
  EXPECT_EQ(counts(out), expected);
  EXPECT_EQ(t.stats().timeOutliers, 2u);
  EXPECT_EQ(out[10].start->reason, SegmentStartReason::kSequenceJump);
  EXPECT_EQ(out[10].start->missingPackets, 2);
  EXPECT_EQ(out[10].start->missingSamples, 50);
  // Two that disagree with each other and with the stream.
  ScienceStreamTracker u;
  out.clear();
  for (int i = 0; i < 10; ++i) u.push(clean(i), out);
  u.push(clean(10, kHourNs), out);
  u.push(clean(11, -2 * kHourNs), out);
  for (int i = 12; i < 20; ++i) u.push(clean(i), out);
  EXPECT_EQ(counts(out), expected);
  EXPECT_EQ(u.stats().timeOutliers, 2u);
  EXPECT_EQ(u.stats().missingSamples, 50u);
  EXPECT_EQ(u.stats().timeSteps, 0u);
}

TEST(StreamTracker, OutlierAtTheSequenceWrap) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 16370; i < 16384; ++i)
    t.push(pkt(i, (i - 16370) * kPacketNs), out);  // counts 16370..16383
  const core::Tt2000Ns next = clean(14).t0;
  t.push(pkt(0, next + kHourNs), out);  // count 0 follows 16383 on; its time does not
  for (int k = 1; k < 10; ++k) t.push(pkt(k, next + k * kPacketNs), out);
  ASSERT_EQ(out.size(), 14u + 9u);
  EXPECT_EQ(out[14].packet.header.sequenceCount, 1);
  EXPECT_EQ(out[14].start->reason, SegmentStartReason::kSequenceJump);
  EXPECT_EQ(out[14].start->missingPackets, 1);
  EXPECT_EQ(out[14].start->missingSamples, 25);
  EXPECT_EQ(t.stats().timeOutliers, 1u);
  // A confirmed step across the wrap.
  ScienceStreamTracker u;
  out.clear();
  for (int i = 16380; i < 16384; ++i) u.push(pkt(i, (i - 16380) * kPacketNs), out);
  for (int k = 0; k < 5; ++k) u.push(pkt(k, kHourNs + k * kPacketNs), out);
  EXPECT_EQ(counts(out), (std::vector<int>{16380, 16381, 16382, 16383, 0, 1, 2, 3, 4}));
  EXPECT_EQ(out[4].start->reason, SegmentStartReason::kTimeJump);
  EXPECT_EQ(u.stats().timeSteps, 1u);
}

TEST(StreamTracker, OutlierWhilePacketsWaitForReordering) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 6; ++i) t.push(clean(i), out);
  t.push(clean(7), out);                       // overtook packet 6: held
  t.push(pkt(6, clean(6).t0 + kHourNs), out);  // count 6, forged time: a candidate
  EXPECT_EQ(out.size(), 6u);
  EXPECT_EQ(t.held(), 2u);
  t.push(clean(6), out);  // the genuine 6 follows on: the candidate is rejected
  t.push(clean(8), out);
  EXPECT_EQ(counts(out), range(0, 9));
  EXPECT_EQ(t.stats().segments, 1u);
  EXPECT_EQ(t.stats().timeOutliers, 1u);
  EXPECT_EQ(t.stats().reordered, 1u);
  // A candidate whose count jumps ahead (packets 13, 14 lost) while nothing is held.
  t.push(clean(9), out);
  t.push(clean(10), out);
  t.push(clean(11), out);
  t.push(clean(12), out);
  t.push(pkt(15, clean(15).t0 + kHourNs), out);
  t.push(clean(16), out);  // a loss of 13, 14, 15 for the stream: held for re-ordering
  t.flush(out);
  EXPECT_EQ(counts(out).back(), 16);
  EXPECT_EQ(out.back().start->missingPackets, 3);
  EXPECT_EQ(out.back().start->missingSamples, 75);
  EXPECT_EQ(t.stats().timeOutliers, 2u);
}

TEST(StreamTracker, ARejectedChainLeavesTheCountOfAHeldPacketToIt) {
  // Packet 5 is lost; 6 waits for it. A forged pair takes counts 5 and 6 (1 h ahead); 7 rejects
  // them. The position moves over 5 (its packet never came) but not over 6: the held 6 is released.
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 5; ++i) t.push(clean(i), out);
  t.push(clean(6), out);
  t.push(clean(5, kHourNs), out);
  t.push(clean(6, kHourNs), out);
  t.push(clean(7), out);
  EXPECT_EQ(counts(out), (std::vector<int>{0, 1, 2, 3, 4, 6, 7}));
  EXPECT_EQ(out[5].start->missingPackets, 1);
  EXPECT_EQ(out[5].start->missingSamples, 25);
  EXPECT_EQ(t.stats().timeOutliers, 2u);
  EXPECT_EQ(t.held(), 0u);
}

TEST(StreamTracker, DuplicatesOfACandidateAndDuringOne) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 5; ++i) t.push(clean(i), out);
  const SciencePacket forged = pkt(5, clean(5).t0 + kHourNs);
  EXPECT_EQ(t.push(forged, out), TrackResult::kTaken);
  EXPECT_EQ(t.push(forged, out), TrackResult::kDuplicate);    // the held candidate again
  EXPECT_EQ(t.push(clean(4), out), TrackResult::kDuplicate);  // a repeat of a released packet
  EXPECT_EQ(t.held(), 1u);                     // the candidate is not disturbed by either
  t.push(pkt(6, clean(6).t0 + kHourNs), out);  // follows on from the candidate
  t.push(pkt(7, clean(7).t0 + kHourNs), out);  // and again: a time step (it was the clock)
  EXPECT_EQ(counts(out), range(0, 8));
  EXPECT_EQ(t.stats().duplicates, 2u);
  EXPECT_EQ(t.stats().timeSteps, 1u);
}

TEST(StreamTracker, ConfirmCountZeroAppliesAtOnceAndLosesNothing) {
  TrackerConfig cfg;
  cfg.timeStepConfirmPackets = 0;
  ScienceStreamTracker t(cfg);
  std::vector<TrackedScience> out;
  for (int i = 0; i < 10; ++i) t.push(clean(i), out);
  t.push(pkt(10, clean(10).t0 + kHourNs), out);
  EXPECT_EQ(out.size(), 11u);  // applied at once
  for (int i = 11; i < 20; ++i) t.push(clean(i), out);
  EXPECT_EQ(counts(out), range(0, 20));  // the stream after it is a step back, not late
  EXPECT_EQ(t.stats().timeSteps, 2u);
  EXPECT_EQ(t.stats().late, 0u);
  EXPECT_EQ(t.stats().missingSamples, 0u);
}

TEST(StreamTracker, ConfirmCountOneAndN) {
  for (int n : {1, 2, 5}) {
    TrackerConfig cfg;
    cfg.timeStepConfirmPackets = n;
    // A real step: confirmed after exactly n packets following on.
    ScienceStreamTracker t(cfg);
    std::vector<TrackedScience> out;
    for (int i = 0; i < 5; ++i) t.push(clean(i), out);
    for (int i = 5; i < 5 + n; ++i) t.push(clean(i, kHourNs), out);
    EXPECT_EQ(out.size(), 5u) << n;
    EXPECT_EQ(t.held(), static_cast<std::size_t>(n)) << n;
    t.push(clean(5 + n, kHourNs), out);
    EXPECT_EQ(counts(out), range(0, 6 + n)) << n;
    EXPECT_EQ(t.stats().timeSteps, 1u) << n;
    // A run of n outliers agreeing with each other is one short: rejected when the stream goes on.
    ScienceStreamTracker u(cfg);
    out.clear();
    for (int i = 0; i < 5; ++i) u.push(clean(i), out);
    for (int i = 5; i < 5 + n; ++i) u.push(clean(i, kHourNs), out);
    for (int i = 5 + n; i < 10 + n; ++i) u.push(clean(i), out);
    EXPECT_EQ(u.stats().timeOutliers, static_cast<std::uint64_t>(n)) << n;
    EXPECT_EQ(u.stats().timeSteps, 0u) << n;
    EXPECT_EQ(out.size(), 10u) << n;
    EXPECT_EQ(u.stats().missingSamples, static_cast<std::uint64_t>(25 * n)) << n;
  }
}

TEST(StreamTracker, FlushRejectsAnUnconfirmedCandidate) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 5; ++i) t.push(clean(i), out);
  t.push(clean(5, kHourNs), out);
  t.push(clean(6, kHourNs), out);  // one short of the two that confirm
  EXPECT_EQ(t.held(), 2u);
  t.flush(out);
  EXPECT_EQ(t.held(), 0u);
  EXPECT_EQ(out.size(), 5u);
  ASSERT_EQ(t.events().rejected.size(), 2u);
  EXPECT_EQ(t.events().rejected[0].reason, RejectReason::kTimeOutlier);
  EXPECT_EQ(t.stats().timeOutliers, 2u);
  // After the flush the stream goes on from its old time base, over the rejected counts.
  t.push(clean(7), out);
  ASSERT_EQ(out.size(), 6u);
  EXPECT_EQ(out.back().start->reason, SegmentStartReason::kSequenceJump);
  EXPECT_EQ(out.back().start->missingSamples, 50);
}

TEST(StreamTracker, AStreamResumingBehindAForgedBaseIsNeverRejectedWholesale) {
  // A forged packet whose count jumps 90 ahead with a time that fits that loss exactly is
  // indistinguishable from one; a hold timeout releases it and it becomes the position. The
  // genuine stream then resumes 90 counts and 90 s behind it: it is not late, it is a time
  // candidate that the packets after it confirm.
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  for (int i = 0; i < 10; ++i) t.push(clean(i), out);
  t.push(clean(100), out);
  t.flush(out);
  EXPECT_EQ(out.size(), 11u);
  for (int i = 10; i < 60; ++i) EXPECT_NE(t.push(clean(i), out), TrackResult::kLate) << i;
  t.flush(out);
  EXPECT_EQ(out.size(), 11u + 50u);
  EXPECT_EQ(t.stats().late, 0u);
  EXPECT_EQ(t.stats().timeSteps, 1u);
}

TEST(StreamTracker, StragglersWithinTheWindowAreLateOthersAreJudgedByWhatFollows) {
  ScienceStreamTracker t;  // window 8: stragglers up to 9 behind are late on arrival
  std::vector<TrackedScience> out;
  for (int i = 0; i < 30; ++i) t.push(clean(i), out);
  EXPECT_EQ(t.push(clean(21), out), TrackResult::kDuplicate);
  EXPECT_EQ(t.push(pkt(20, clean(20).t0 + 1'000'000), out), TrackResult::kLate);  // 9 behind
  EXPECT_EQ(t.push(pkt(19, clean(19).t0 + 1'000'000), out),
            TrackResult::kTaken);  // 10 behind: held
  t.push(clean(30), out);          // the stream goes on: the old one was a straggler after all
  ASSERT_EQ(t.events().rejected.size(), 1u);
  EXPECT_EQ(t.events().rejected[0].reason, RejectReason::kLate);
  EXPECT_EQ(t.stats().late, 2u);
  EXPECT_EQ(counts(out), range(0, 31));
}

TEST(AuxStreamTracker, DuplicatesAndLate) {
  AuxStreamTracker t(AuxKind::kAttitude);
  std::vector<AuxPacket> out;
  auto att = [](int seq, core::Tt2000Ns time) {
    AttitudePacket a;
    a.header.sequenceCount = static_cast<std::uint16_t>(seq);
    a.time = time;
    return AuxPacket(a);
  };
  EXPECT_EQ(t.push(att(1, 100), out), TrackResult::kTaken);
  EXPECT_EQ(t.push(att(1, 100), out), TrackResult::kDuplicate);
  EXPECT_EQ(t.push(att(3, 300), out), TrackResult::kTaken);
  EXPECT_EQ(t.push(att(2, 200), out), TrackResult::kLate);
  EXPECT_EQ(t.stats().taken, 2u);
  EXPECT_EQ(out.size(), 2u);
  // A forged attitude far ahead is taken (attitudes may jump ahead); the stream after it is a
  // step back, confirmed by the packets that follow, not rejected as late.
  EXPECT_EQ(t.push(att(4, kHourNs * 1000), out), TrackResult::kTaken);
  for (int i = 5; i < 10; ++i) EXPECT_EQ(t.push(att(i, i * 100), out), TrackResult::kTaken) << i;
  EXPECT_EQ(out.size(), 8u);
  EXPECT_EQ(t.stats().timeSteps, 1u);
  EXPECT_EQ(t.stats().late, 1u);
}

SunPulsePacket pulse(int seq, core::Tt2000Ns t, std::uint32_t periodUs = 4'000'000) {
  SunPulsePacket p;
  p.header.sequenceCount = static_cast<std::uint16_t>(seq % kSequenceModulus);
  p.time = t;
  p.spinPeriodUs = periodUs;
  p.spacecraft = 1;
  return p;
}
constexpr core::Tt2000Ns kSpinNs = 4'000'000'000;

std::vector<core::Tt2000Ns> times(const std::vector<AuxPacket>& out) {
  std::vector<core::Tt2000Ns> v;
  for (const auto& a : out) v.push_back(std::get<SunPulsePacket>(a).time);
  return v;
}

TEST(AuxStreamTracker, SunPulseOutliersAreRejectedMissingPulsesFit) {
  for (const core::Tt2000Ns bad :
       {core::cucToTt2000({0xFFFFFFFF, 0}), 10 * kSpinNs + kSpinNs / 3, -3 * kHourNs}) {
    AuxStreamTracker t(AuxKind::kSunPulse);
    std::vector<AuxPacket> out;
    for (int i = 0; i < 10; ++i) EXPECT_EQ(t.push(pulse(i, i * kSpinNs), out), TrackResult::kTaken);
    EXPECT_EQ(t.push(pulse(10, bad), out), TrackResult::kTaken);  // held
    EXPECT_EQ(t.held(), 1u);
    // The next pulses follow on from the old time base (two spins: pulse 10's own place is empty).
    for (int i = 11; i < 40; ++i)
      EXPECT_EQ(t.push(pulse(i, i * kSpinNs), out), TrackResult::kTaken) << i;
    EXPECT_EQ(out.size(), 39u) << bad;
    EXPECT_EQ(t.stats().timeOutliers, 1u);
    EXPECT_EQ(t.stats().late, 0u);
    ASSERT_EQ(t.events().rejected.size(), 0u);  // it was rejected by the push of pulse 11
  }
  // Missing pulses (no packet, no count: two spins between counts) and a 0.1 % period change fit.
  AuxStreamTracker t(AuxKind::kSunPulse);
  std::vector<AuxPacket> out;
  t.push(pulse(0, 0), out);
  t.push(pulse(1, 2 * kSpinNs), out);
  t.push(pulse(2, 3 * kSpinNs + 4'000'000, 4'004'000), out);
  t.push(pulse(5, 6 * kSpinNs + 16'000'000, 4'004'000), out);  // three pulse packets lost
  EXPECT_EQ(out.size(), 4u);
  EXPECT_EQ(t.held(), 0u);
}

TEST(AuxStreamTracker, SunPulseClockStepIsConfirmed) {
  AuxStreamTracker t(AuxKind::kSunPulse);
  std::vector<AuxPacket> out;
  for (int i = 0; i < 10; ++i) t.push(pulse(i, i * kSpinNs), out);
  for (int i = 10; i < 20; ++i) t.push(pulse(i, i * kSpinNs - 3 * kHourNs + 1234567), out);
  EXPECT_EQ(out.size(), 20u);
  EXPECT_EQ(t.stats().timeSteps, 1u);
  EXPECT_EQ(t.stats().late, 0u);
  EXPECT_EQ(times(out)[10], 10 * kSpinNs - 3 * kHourNs + 1234567);
  // An unconfirmed candidate at the end of input is rejected, counted.
  t.push(pulse(20, 0), out);
  t.flush();
  ASSERT_EQ(t.events().rejected.size(), 1u);
  EXPECT_EQ(t.events().rejected[0].reason, RejectReason::kTimeOutlier);
  EXPECT_EQ(t.held(), 0u);
}

// FGM packets (ICD 10) of n vectors at 44643 us: each follows on at the last one's time plus
// n periods (ICD 8 v1.2 as for science).
FgmPacket fgmPacket(int seq, core::Tt2000Ns t, int n = 22, std::uint32_t periodUs = 44643) {
  FgmPacket p;
  p.header.sequenceCount = static_cast<std::uint16_t>(seq % kSequenceModulus);
  p.time = t;
  p.periodUs = periodUs;
  p.n = static_cast<std::uint16_t>(n);
  p.b.assign(static_cast<std::size_t>(n), {1.0f, 2.0f, 3.0f});
  p.spacecraft = 1;
  return p;
}
constexpr core::Tt2000Ns kFgmPacketNs = 22LL * 44'643'000;

TEST(AuxStreamTracker, FgmFollowsOnLossesFitOutliersAreRejected) {
  AuxStreamTracker t(AuxKind::kFgm);
  std::vector<AuxPacket> out;
  // Follows on (CUC rounding: within the 100 us tolerance), then two packets lost (count + 3,
  // time where they would have put it), then a packet of another length and period.
  EXPECT_EQ(t.push(fgmPacket(0, 0), out), TrackResult::kTaken);
  EXPECT_EQ(t.push(fgmPacket(1, kFgmPacketNs + 15'000), out), TrackResult::kTaken);
  EXPECT_EQ(t.push(fgmPacket(4, 4 * kFgmPacketNs), out), TrackResult::kTaken);
  EXPECT_EQ(t.push(fgmPacket(5, 5 * kFgmPacketNs, 4, 4'000'000), out), TrackResult::kTaken);
  EXPECT_EQ(t.push(fgmPacket(6, 5 * kFgmPacketNs + 16'000'000'000, 4, 4'000'000), out),
            TrackResult::kTaken);
  EXPECT_EQ(out.size(), 5u);
  EXPECT_EQ(t.held(), 0u);
  // A packet 1 ms off is a candidate; the next ones follow on from the old base: a time outlier.
  core::Tt2000Ns next = 5 * kFgmPacketNs + 32'000'000'000;
  t.push(fgmPacket(7, next + 1'000'000, 4, 4'000'000), out);
  EXPECT_EQ(t.held(), 1u);
  t.push(fgmPacket(8, next + 16'000'000'000, 4, 4'000'000), out);
  EXPECT_EQ(t.held(), 0u);
  EXPECT_EQ(t.stats().timeOutliers, 1u);
  EXPECT_EQ(out.size(), 6u);
  // A duplicate and a packet behind the position.
  EXPECT_EQ(t.push(fgmPacket(8, next + 16'000'000'000, 4, 4'000'000), out),
            TrackResult::kDuplicate);
  EXPECT_EQ(t.push(fgmPacket(2, 2 * kFgmPacketNs), out), TrackResult::kLate);
  // A clock step confirmed by the two packets after it.
  const core::Tt2000Ns stepped = next - 3 * kHourNs;
  for (int i = 0; i < 3; ++i)
    t.push(fgmPacket(9 + i, stepped + i * 16'000'000'000, 4, 4'000'000), out);
  EXPECT_EQ(t.stats().timeSteps, 1u);
  EXPECT_EQ(out.size(), 9u);
  EXPECT_EQ(std::get<FgmPacket>(out.back()).time, stepped + 2 * 16'000'000'000);
}

}  // namespace
}  // namespace staff::telemetry
