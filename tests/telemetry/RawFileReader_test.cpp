// Tests of telemetry/RawFileReader (ICD 1): plain concatenation, garbage between packets, damaged
// packets, a truncated tail; and the writer.
#include "telemetry/RawFileReader.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "telemetry/Crc16.hpp"
#include "telemetry/PacketDecoder.hpp"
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
    if (i % 3 == 0)
      out.push_back(
          encodeSunPulsePacket(0x102, static_cast<std::uint16_t>(i), h.t0 + 5, 1, 4'000'000));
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
    if (i == 2)
      s.append(ps[i].begin(), ps[i].begin() + 50);  // cut short, followed by packet 3
    else
      s.append(ps[i].begin(), ps[i].end());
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
// 60 000 octets, each checked with two confirming ones, about 4.5 G CRC octets (9 s of CPU at -O2
// before the fix). The CRC of a candidate now costs constant time (running CRCs); the framing is
// unchanged.
TEST(RawFileReader, LongClaimedLengthsInGarbageCostLinearWork) {
  constexpr std::size_t kField = 60000 - kPrimaryHeaderSize - 1;
  // Every 8 octets a header with valid fixed fields claiming 60 000 octets (a multiple of 8, so
  // the header after it is plausible too); no other offset has valid fixed fields.
  const std::string unit{0x08,
                         0x00,
                         static_cast<char>(0xC0),
                         0x00,
                         static_cast<char>(kField >> 8),
                         static_cast<char>(kField & 0xFF),
                         0x00,
                         0x00};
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

// The framing rules of RawFileReader.hpp over the whole input in memory, one octet at a time, every
// CRC computed directly: no buffer, no running CRCs, no skipping ahead. The reader must return the
// same candidates at the same offsets with the same counters, however it buffers and checks.
class FlatReader {
 public:
  explicit FlatReader(const std::string& s)
      : d_(reinterpret_cast<const std::uint8_t*>(s.data())), n_(s.size()) {}

  bool next(std::vector<std::uint8_t>& packet, std::uint64_t& offset) {
    for (;;) {
      const std::size_t rest = n_ - pos_;
      if (rest == 0) return false;
      if (rest < kPrimaryHeaderSize) {
        stats.truncatedTailBytes += rest;
        skip(rest);
        return false;
      }
      const std::size_t len = plausible(pos_);
      if (len == 0) {
        skip(1);
        continue;
      }
      if (len > rest) {
        bool later = tailPacketAt_ > pos_;
        for (std::size_t at = 1; at + kMinPacketSize <= rest && !later; ++at) {
          const std::size_t l2 = plausible(pos_ + at);
          later = l2 != 0 && at + l2 <= rest && crcOk(pos_ + at, l2);
          if (later) tailPacketAt_ = pos_ + at;
        }
        if (!later) {
          stats.truncatedTailBytes += rest;
          skip(rest);
          return false;
        }
        skip(1);
        continue;
      }
      if (!(crcOk(pos_, len) || pos_ + len == n_ || confirmed(pos_ + len, 2))) {
        skip(1);
        continue;
      }
      skipping_ = false;
      packet.assign(d_ + pos_, d_ + pos_ + len);
      offset = pos_;
      pos_ += len;
      ++stats.packets;
      return true;
    }
  }
  RawReadStats stats;

 private:
  std::size_t plausible(std::size_t at) const {
    if (at + kPrimaryHeaderSize > n_) return 0;
    const PrimaryHeader h = parsePrimaryHeader(d_ + at);
    return primaryHeaderFixedFieldsValid(h) && h.totalLength() >= kMinPacketSize ? h.totalLength()
                                                                                 : 0;
  }
  bool crcOk(std::size_t at, std::size_t len) {
    ++stats.crcChecks;
    return crc16CcittFalse(std::span(d_ + at, len - kCrcSize)) ==
           readBe16(d_ + at + len - kCrcSize);
  }
  bool confirmed(std::size_t at, int depth) {
    const std::size_t len = plausible(at);
    if (len == 0 || at + len > n_) return false;
    if (crcOk(at, len)) return true;
    if (depth == 0) return false;
    return at + len == n_ || confirmed(at + len, depth - 1);
  }
  void skip(std::size_t k) {
    if (!skipping_) ++stats.resyncs;
    skipping_ = true;
    stats.skippedBytes += k;
    pos_ += k;
  }
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t pos_ = 0;
  std::size_t tailPacketAt_ = 0;
  bool skipping_ = false;
};

// Random streams of good, damaged and cut packets, garbage and plausible headers claiming any
// length, from a few octets to about 2 MB (buffer growth, compaction and chunk boundaries).
TEST(RawFileReader, FramesExactlyAsTheFlatReference) {
  std::mt19937_64 rng(20261216);
  const auto pool = somePackets(40, 300);
  for (int trial = 0; trial < 400; ++trial) {
    std::string s;
    const int parts = static_cast<int>(rng() % (trial % 20 == 0 ? 4000 : 20));
    for (int j = 0; j < parts; ++j) {
      const auto& p = pool[rng() % pool.size()];
      switch (rng() % 6) {
        case 0:
        case 1:
        case 2:
          s.append(p.begin(), p.end());
          break;
        case 3:
          for (std::uint64_t k = rng() % 50; k > 0; --k) s += static_cast<char>(rng());
          break;
        case 4: {  // a plausible header claiming a random length
          const auto field = static_cast<std::uint16_t>(rng() % 3 != 0 ? rng() % 2000 : rng());
          s += static_cast<char>(0x08 | (rng() & 7));
          s += static_cast<char>(rng());
          s += static_cast<char>(0xC0 | (rng() & 0x3F));
          s += static_cast<char>(rng());
          s += static_cast<char>(field >> 8);
          s += static_cast<char>(field & 0xFF);
          break;
        }
        default: {  // a damaged or cut packet
          auto q = p;
          q[rng() % q.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
          s.append(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(
                                              rng() % 3 != 0 ? q.size() : rng() % q.size()));
        }
      }
    }
    const ReadBack rb = readAll(s);
    FlatReader flat(s);
    std::vector<std::uint8_t> packet;
    std::uint64_t offset = 0;
    std::size_t i = 0;
    for (; flat.next(packet, offset); ++i) {
      ASSERT_LT(i, rb.packets.size()) << "trial " << trial;
      ASSERT_EQ(rb.offsets[i], offset) << "trial " << trial;
      ASSERT_EQ(rb.packets[i], packet) << "trial " << trial;
    }
    ASSERT_EQ(i, rb.packets.size()) << "trial " << trial;
    EXPECT_EQ(rb.stats.bytesRead, s.size());
    EXPECT_EQ(rb.stats.packets, flat.stats.packets);
    EXPECT_EQ(rb.stats.skippedBytes, flat.stats.skippedBytes) << "trial " << trial;
    EXPECT_EQ(rb.stats.resyncs, flat.stats.resyncs) << "trial " << trial;
    EXPECT_EQ(rb.stats.truncatedTailBytes, flat.stats.truncatedTailBytes) << "trial " << trial;
    EXPECT_EQ(rb.stats.crcChecks, flat.stats.crcChecks) << "trial " << trial;
  }
}

}  // namespace
}  // namespace staff::telemetry
