// Tests of telemetry/StreamTracker (ICD 8): segments, gaps with missing samples, duplicates, late
// packets and the bounded reorder window.
#include "telemetry/StreamTracker.hpp"

#include <gtest/gtest.h>

#include "core/Error.hpp"

namespace staff::telemetry {
namespace {

constexpr std::int64_t kNbrNs = 40'000'000;  // 25 Hz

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

TEST(StreamTracker, TimeWithinToleranceContinues) {
  ScienceStreamTracker t;
  std::vector<TrackedScience> out;
  t.push(pkt(0, 0), out);
  t.push(pkt(1, 25 * kNbrNs + 99'000), out);  // 99 us late: within 100 us
  t.push(pkt(2, 50 * kNbrNs + 99'000 + 101'000), out);  // 101 us late relative to the previous
  ASSERT_EQ(out.size(), 3u);
  EXPECT_FALSE(out[1].start.has_value());
  ASSERT_TRUE(out[2].start.has_value());
  EXPECT_EQ(out[2].start->reason, SegmentStartReason::kTimeJump);
  EXPECT_EQ(out[2].start->missingSamples, 0);  // a 0.1 ms jump is no whole sample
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
  // Same time, different count: not a duplicate (ICD 8 needs count and time), and late.
  EXPECT_EQ(t.push(pkt(9, 25 * kNbrNs), out), TrackResult::kLate);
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

TEST(StreamTracker, InvalidConfigRejected) {
  TrackerConfig cfg;
  cfg.timeToleranceNs = 0;
  EXPECT_THROW(cfg.validate(), core::ConfigError);
  cfg = {};
  cfg.reorderWindowPackets = -1;
  EXPECT_THROW(ScienceStreamTracker{cfg}, core::ConfigError);
}

TEST(AuxStreamTracker, DuplicatesAndLate) {
  AuxStreamTracker t;
  EXPECT_EQ(t.push(1, 100), TrackResult::kTaken);
  EXPECT_EQ(t.push(1, 100), TrackResult::kDuplicate);
  EXPECT_EQ(t.push(3, 300), TrackResult::kTaken);
  EXPECT_EQ(t.push(2, 200), TrackResult::kLate);
  EXPECT_EQ(t.stats().taken, 2u);
}

}  // namespace
}  // namespace staff::telemetry
