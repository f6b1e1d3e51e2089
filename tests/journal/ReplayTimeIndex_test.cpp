// Tests of transport/ReplayTimeIndex: the offset a seek reads from never has a packet of the
// target time or later before it, packets slightly out of time order included; bounded memory.
#include "journal/ReplayTimeIndex.hpp"

#include <gtest/gtest.h>

#include <random>

namespace staff::transport {
namespace {

constexpr std::int64_t kS = core::kNsPerSecond;

TEST(ReplayTimeIndex, NothingIndexedCannotSay) {
  ReplayTimeIndex idx;
  EXPECT_FALSE(idx.seekOffset(0));
  EXPECT_FALSE(idx.latest());
}

TEST(ReplayTimeIndex, SeekOffsetIsTheLastEntryWithOnlyEarlierPacketsBeforeIt) {
  ReplayTimeIndex idx;
  // One packet a second, 100 octets each, from offset 0.
  for (int i = 0; i < 10; ++i) idx.add(100u * static_cast<unsigned>(i), 1000 * kS + i * kS);
  EXPECT_EQ(idx.latest(), 1009 * kS);
  EXPECT_EQ(idx.seekOffset(0), 0u);                // before everything: the start
  EXPECT_EQ(idx.seekOffset(1000 * kS), 0u);        // the first packet's own time
  EXPECT_EQ(idx.seekOffset(1005 * kS), 500u);      // exactly a packet's time: that packet
  EXPECT_EQ(idx.seekOffset(1005 * kS + 1), 600u);  // between: everything before 600 is earlier
  EXPECT_EQ(idx.seekOffset(1009 * kS), 900u);
  EXPECT_FALSE(idx.seekOffset(1009 * kS + 1));  // after what was read: skip forward instead
  // Offsets read again (a seek back, a second pass) add nothing.
  idx.add(300, 1003 * kS);
  EXPECT_EQ(idx.size(), 10u);
}

// Interleaved streams: a packet slightly earlier than one before it. Whatever the target, no
// packet of time >= target lies before the offset (checked against every packet: the reference).
TEST(ReplayTimeIndex, NoPacketAtOrAfterTheTargetIsBeforeTheOffset) {
  std::mt19937_64 rng(20261217);
  std::uniform_int_distribution<std::int64_t> jitter(-3 * kS / 2, 3 * kS / 2);
  std::vector<std::pair<std::uint64_t, std::int64_t>> packets;  // (offset, time)
  ReplayTimeIndex idx;
  for (int i = 0; i < 5000; ++i) {
    const std::uint64_t off = 64u * static_cast<unsigned>(i);
    const std::int64_t t = i * kS / 4 + jitter(rng);
    packets.emplace_back(off, t);
    idx.add(off, t);
  }
  std::uniform_int_distribution<std::int64_t> target(-2 * kS, 1250 * kS);
  for (int k = 0; k < 2000; ++k) {
    const std::int64_t t = target(rng);
    const auto from = idx.seekOffset(t);
    ASSERT_TRUE(from) << t;
    for (const auto& [off, pt] : packets) {
      if (off >= *from) break;
      ASSERT_LT(pt, t) << "packet at " << off << " before offset " << *from;
    }
  }
}

TEST(ReplayTimeIndex, MemoryStaysBoundedAndSeeksStayCorrect) {
  ReplayTimeIndex idx;
  const int n = static_cast<int>(ReplayTimeIndex::kMaxEntries) * 3;  // 3x the entries at 1 s
  for (int i = 0; i < n; ++i) idx.add(10u * static_cast<unsigned>(i), i * kS);
  EXPECT_LE(idx.size(), ReplayTimeIndex::kMaxEntries);
  EXPECT_GE(idx.strideNs(), 2 * kS);
  const auto from = idx.seekOffset(100000 * kS);
  ASSERT_TRUE(from);
  EXPECT_LE(*from, 1'000'000u);  // not after the packet of that time
  EXPECT_GE(*from,
            1'000'000u - 10u * static_cast<unsigned>(idx.strideNs() / kS));  // within a stride
}

}  // namespace
}  // namespace staff::transport
