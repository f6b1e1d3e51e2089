// Tests of telemetry/RawFileReader (ICD 1): plain concatenation, garbage between packets, damaged
// packets, a truncated tail; and the writer.
#include "telemetry/RawFileReader.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "telemetry/PacketEncoder.hpp"

namespace staff::telemetry {
namespace {

std::vector<std::vector<std::uint8_t>> somePackets(int count, int n = 100) {
  std::vector<std::vector<std::uint8_t>> out;
  std::vector<std::uint16_t> x(n), y(n), z(n);
  for (int i = 0; i < count; ++i) {
    for (int k = 0; k < n; ++k) {
      x[k] = static_cast<std::uint16_t>(30000 + 10 * k + i);
      y[k] = static_cast<std::uint16_t>(20000 - 3 * k);
      z[k] = static_cast<std::uint16_t>(40000 + (k % 7));
    }
    ScienceHeader h;
    h.apid = 0x101;
    h.sequenceCount = static_cast<std::uint16_t>(i);
    h.t0 = i * 4'000'000'000LL;
    out.push_back(encodeSciencePacket(h, {x, y, z}));
    if (i % 3 == 0) out.push_back(encodeSunPulsePacket(0x102, static_cast<std::uint16_t>(i), h.t0 + 5, 1, 4'000'000));
  }
  return out;
}

struct ReadBack {
  std::vector<std::vector<std::uint8_t>> packets;
  std::vector<std::uint64_t> offsets;
  RawReadStats stats;
};

ReadBack readAll(const std::string& bytes) {
  std::istringstream in(bytes);
  RawFileReader r(in);
  ReadBack rb;
  std::span<const std::uint8_t> p;
  std::uint64_t off = 0;
  while (r.next(p, off)) {
    rb.packets.emplace_back(p.begin(), p.end());
    rb.offsets.push_back(off);
  }
  rb.stats = r.stats();
  return rb;
}

std::string concat(const std::vector<std::vector<std::uint8_t>>& ps) {
  std::string s;
  for (const auto& p : ps) s.append(p.begin(), p.end());
  return s;
}

TEST(RawFileReader, PlainConcatenation) {
  const auto ps = somePackets(50);
  const ReadBack rb = readAll(concat(ps));
  EXPECT_EQ(rb.packets, ps);
  EXPECT_EQ(rb.stats.skippedBytes, 0u);
  EXPECT_EQ(rb.stats.resyncs, 0u);
  EXPECT_EQ(rb.offsets[1], ps[0].size());
}

TEST(RawFileReader, GarbageBetweenPacketsIsSkippedAndCounted) {
  const auto ps = somePackets(30);
  std::mt19937 rng(7);
  std::string s;
  std::uint64_t garbage = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    s.append(ps[i].begin(), ps[i].end());
    if (i % 4 == 1) {
      const int len = 1 + static_cast<int>(rng() % 300);
      for (int k = 0; k < len; ++k) s.push_back(static_cast<char>(rng()));
      garbage += static_cast<std::uint64_t>(len);
    }
  }
  const ReadBack rb = readAll(s);
  EXPECT_EQ(rb.packets, ps);
  EXPECT_EQ(rb.stats.skippedBytes, garbage);
  EXPECT_GE(rb.stats.resyncs, 1u);
}

TEST(RawFileReader, DamagedPacketIsReturnedForTheDecoderToReject) {
  auto ps = somePackets(10);
  ps[3][40] ^= 0x55;  // payload damage: the header is intact, the CRC fails
  ps[4][30] ^= 0x01;  // and the next one too
  const ReadBack rb = readAll(concat(ps));
  EXPECT_EQ(rb.packets, ps);
  EXPECT_EQ(rb.stats.skippedBytes, 0u);
}

TEST(RawFileReader, DamagedLastPacketIsReturned) {
  auto ps = somePackets(3);
  ps.back()[20] ^= 0x10;
  const ReadBack rb = readAll(concat(ps));
  EXPECT_EQ(rb.packets, ps);
}

TEST(RawFileReader, TruncatedTail) {
  const auto ps = somePackets(5);
  std::string s = concat(ps);
  const std::size_t cut = 17;
  s.resize(s.size() - cut);
  const ReadBack rb = readAll(s);
  ASSERT_EQ(rb.packets.size(), ps.size() - 1);
  EXPECT_EQ(rb.stats.truncatedTailBytes, ps.back().size() - cut);
  EXPECT_EQ(rb.stats.skippedBytes, ps.back().size() - cut);
}

TEST(RawFileReader, TruncatedPacketMidStreamIsSkipped) {
  auto ps = somePackets(6);
  std::string s;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (i == 2) s.append(ps[i].begin(), ps[i].begin() + 50);  // cut short, followed by packet 3
    else s.append(ps[i].begin(), ps[i].end());
  }
  const ReadBack rb = readAll(s);
  auto expected = ps;
  expected.erase(expected.begin() + 2);
  EXPECT_EQ(rb.packets, expected);
  EXPECT_EQ(rb.stats.skippedBytes, 50u);
}

TEST(RawFileReader, EmptyAndTinyInputs) {
  EXPECT_TRUE(readAll("").packets.empty());
  const ReadBack rb = readAll("\x08\x01");
  EXPECT_TRUE(rb.packets.empty());
  EXPECT_EQ(rb.stats.truncatedTailBytes, 2u);
}

TEST(RawFileReader, LargePacketsAcrossChunkBoundaries) {
  const auto ps = somePackets(40, 4096);  // ~18 KiB each: many chunk boundaries inside packets
  const ReadBack rb = readAll(concat(ps));
  EXPECT_EQ(rb.packets, ps);
}

TEST(RawFileWriter, WritesWhatTheReaderReads) {
  const auto ps = somePackets(8);
  const std::string path = ::testing::TempDir() + "/writer_test.dwp";
  {
    RawFileWriter w(path);
    ASSERT_TRUE(w.ok());
    for (const auto& p : ps) ASSERT_TRUE(w.write(p));
    ASSERT_TRUE(w.flush());
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(readAll(ss.str()).packets, ps);
  std::remove(path.c_str());
  EXPECT_FALSE(RawFileWriter("/nonexistent-dir/x.dwp").ok());
}

// Regression (found by profiling fuzz_raw_file_reader): every header near the end of the input that
// claimed more octets than remain rescanned the whole rest for a good packet, so a tail of such
// headers before one good packet took quadratic time (48 KB: 21 s). The scan result is now kept.
TEST(RawFileReader, CutHeadersInTheTailCostLinearWork) {
  constexpr int kPairs = 2000;
  auto header = [](std::size_t total) {  // fixed fields valid, no valid CRC behind it
    const std::size_t field = total - kPrimaryHeaderSize - 1;
    return std::string{0x09,
                       0x01,
                       static_cast<char>(0xC0),
                       0x00,
                       static_cast<char>(field >> 8),
                       static_cast<char>(field & 0xFF)};
  };
  std::string s;
  for (int i = 0; i < kPairs; ++i) s += header(65000) + header(1000);  // cut-looking, then bad CRC
  const auto good = encodeSunPulsePacket(0x102, 1, 0, 1, 4'000'000);
  s.append(good.begin(), good.end());
  const ReadBack rb = readAll(s);
  ASSERT_EQ(rb.packets.size(), 1u);
  EXPECT_EQ(rb.packets[0], good);
  EXPECT_EQ(rb.stats.skippedBytes, 12u * kPairs);
  EXPECT_EQ(rb.stats.truncatedTailBytes, 0u);
  // One CRC per fitting header where the reader stands, one per header of a single tail scan.
  EXPECT_LE(rb.stats.crcChecks, 3u * kPairs);
}

// Regression (found by profiling fuzz_raw_file_reader): the CRC check of a candidate ran over the
// whole length its header claimed, at every octet of a garbage run, so garbage dense with
// plausible headers claiming long packets cost O(garbage x length): here 25 K headers claiming
// 60 000 octets, each checked with two confirming ones, about 4.5 G CRC octets (9 s of CPU at -O2 before
// the fix). The CRC of a candidate now costs constant time (running CRCs); the framing is unchanged.
TEST(RawFileReader, LongClaimedLengthsInGarbageCostLinearWork) {
  constexpr std::size_t kField = 60000 - kPrimaryHeaderSize - 1;
  // Every 8 octets a header with valid fixed fields claiming 60 000 octets (a multiple of 8, so
  // the header after it is plausible too); no other offset has valid fixed fields.
  const std::string unit{0x08, 0x00, static_cast<char>(0xC0), 0x00, static_cast<char>(kField >> 8),
                         static_cast<char>(kField & 0xFF), 0x00, 0x00};
  std::string garbage;
  for (int i = 0; i < 32768; ++i) garbage += unit;
  // The garbage ends the input (good packets after it would make the headers whose chain of
  // claimed lengths ends at one of them damaged packets: a different, tested case), 4 octets off
  // the period so that no chain ends exactly at the end of the input either.
  garbage.append(4, '\0');
  const auto ps = somePackets(30);
  const std::string good = concat(ps);
  const ReadBack rb = readAll(good + garbage);
  ASSERT_EQ(rb.packets.size(), ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) EXPECT_EQ(rb.packets[i], ps[i]);
  EXPECT_EQ(rb.stats.skippedBytes, garbage.size());
  EXPECT_EQ(rb.stats.resyncs, 1u);
  EXPECT_GE(rb.stats.crcChecks, 3 * (garbage.size() - 180000) / 8);  // 3 CRCs at most headers
  EXPECT_LE(rb.stats.crcChecks, 5 * (good.size() + garbage.size()));
}

}  // namespace
}  // namespace staff::telemetry
