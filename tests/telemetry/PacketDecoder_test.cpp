// Tests of telemetry/PacketDecoder against hand-checked golden packets (ICD 2-7) and one test per
// rejection reason (ICD 8).
#include "telemetry/PacketDecoder.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <random>
#include <stdexcept>

#include "telemetry/Crc16.hpp"
#include "telemetry/Golden.hpp"
#include "telemetry/PacketEncoder.hpp"
#include "telemetry/ReferenceDecoder.hpp"

namespace staff::telemetry {
namespace {

using namespace core;

// Recomputes the CRC after a test has edited a packet, so that only the edited field is wrong.
std::vector<std::uint8_t> withCrc(std::vector<std::uint8_t> p) {
  const auto crc = crc16CcittFalse(std::span<const std::uint8_t>(p.data(), p.size() - 2));
  p[p.size() - 2] = static_cast<std::uint8_t>(crc >> 8);
  p[p.size() - 1] = static_cast<std::uint8_t>(crc);
  return p;
}

TEST(Crc16, CheckValue) {  // ICD 7
  const std::string s = "123456789";
  EXPECT_EQ(crc16CcittFalse(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size())),
            0x29B1);
  EXPECT_EQ(crc16CcittFalse({}), 0xFFFF);
}

// The CRC of any span from running CRCs (RawFileReader's framing) equals the direct CRC.
TEST(Crc16, SpanFromRunningCrcsEqualsDirectCrc) {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> data(70000);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  const std::uint16_t start = 0x1234;  // running CRCs may start anywhere
  std::vector<std::uint16_t> running(data.size() + 1);
  running[0] = start;
  crc16Running(data, start, running.data() + 1);
  for (std::size_t k = 0; k < data.size(); k += 997) {
    ASSERT_EQ(running[k + 1], crc16CcittFalse(std::span(data).first(k + 1), start));
  }
  std::uniform_int_distribution<std::size_t> pos(0, data.size());
  for (int i = 0; i < 2000; ++i) {
    std::size_t a = pos(rng), b = pos(rng);
    if (i < 20)
      b = std::min(data.size(), a + static_cast<std::size_t>(i));  // short and empty spans
    if (a > b) std::swap(a, b);
    const auto direct = crc16CcittFalse(std::span(data).subspan(a, b - a));
    EXPECT_EQ(
        crc16AfterZeros(static_cast<std::uint16_t>(kCrcInit ^ running[a]), b - a) ^ running[b],
        direct)
        << a << ".." << b;
  }
  EXPECT_EQ(crc16AfterZeros(0xBEEF, 0), 0xBEEF);
  const std::vector<std::uint8_t> zeros(300, 0);
  EXPECT_EQ(crc16AfterZeros(0xBEEF, zeros.size()), crc16CcittFalse(zeros, 0xBEEF));
}

// Every running CRC (crc16Running, four octets per step) equals the octet-by-octet register of
// the definition (ICD 7), for every length 0 .. 70 (the 1-3 octet tails) and a long buffer, from
// several start values.
TEST(Crc16, RunningCrcsEqualTheOctetLoop) {
  std::mt19937 rng(11);
  std::vector<std::uint8_t> data(5003);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  auto bitwise = [](std::uint16_t crc, std::uint8_t byte) {  // MSB first, polynomial 0x1021
    crc = static_cast<std::uint16_t>(crc ^ (byte << 8));
    for (int b = 0; b < 8; ++b)
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x1021 : (crc << 1));
    return crc;
  };
  for (const std::uint16_t start :
       {std::uint16_t{0xFFFF}, std::uint16_t{0}, std::uint16_t{0x1234}}) {
    for (std::size_t len = 0; len <= data.size(); len = len < 70 ? len + 1 : data.size() + 1) {
      const std::size_t n = std::min(len, data.size());
      std::vector<std::uint16_t> got(n + 1, 0xABCD);  // one more: nothing written past n
      crc16Running(std::span(data).first(n), start, got.data());
      std::uint16_t want = start;
      for (std::size_t k = 0; k < n; ++k) {
        want = bitwise(want, data[k]);
        ASSERT_EQ(got[k], want) << "start " << start << " length " << n << " octet " << k;
      }
      ASSERT_EQ(got[n], 0xABCD) << n;
    }
  }
}

TEST(PacketDecoder, GoldenDelta12) {  // ICD 2, 3, 4 compression 0
  const auto& b = golden::kGoldenDelta12;
  const PrimaryHeader h = parsePrimaryHeader(b.data());
  EXPECT_EQ(h.version, 0);
  EXPECT_EQ(h.type, 0);
  EXPECT_TRUE(h.secondaryHeader);
  EXPECT_EQ(h.apid, 0x101);
  EXPECT_EQ(h.sequenceFlags, 3);
  EXPECT_EQ(h.sequenceCount, 5);
  EXPECT_EQ(h.dataLength, 35);  // 6 + 7 + 3 * 7 + 2 octets, minus 1
  EXPECT_EQ(h.totalLength(), b.size());

  PacketDecoder d(ApidMap::defaults());
  const DecodeStatus st = d.decode(b);
  ASSERT_TRUE(st.ok) << rejectReasonName(st.reason);
  EXPECT_EQ(st.kind, PacketKind::kScience);
  EXPECT_FALSE(st.nonzeroPadding);
  const SciencePacket& p = d.science();
  EXPECT_EQ(p.cuc.coarse, 0x4F0A1B2Cu);
  EXPECT_EQ(p.cuc.fine, 0x8000);
  // 0x4F0A1B2C = 1326062380 s + 0.5 s - 1325419167.816 s = 643212.684 s
  EXPECT_EQ(p.t0, 643212684000000);
  EXPECT_EQ(p.spacecraft, 1);
  EXPECT_EQ(p.rate, BitRate::kNbr);
  EXPECT_EQ(p.compression, Compression::kDelta12);
  EXPECT_EQ(p.shift, 0);
  EXPECT_EQ(p.n, 4);
  EXPECT_EQ(p.counts[0], (std::vector<std::uint16_t>{32768, 32769, 32768, 34815}));
  EXPECT_EQ(p.counts[1], (std::vector<std::uint16_t>{4096, 4096, 4101, 2053}));
  EXPECT_EQ(p.counts[2], (std::vector<std::uint16_t>{65535, 65534, 65532, 65529}));
  // z[0] = 65535 saturated; sample 3: x delta +2047 and y delta -2048 are slew-limited.
  EXPECT_EQ(p.flags, (std::vector<QualityFlags>{kAdcSaturated | kAdcSaturatedZ, 0, 0,
                                                kSlewLimited | kSlewLimitedX | kSlewLimitedY}));
}

TEST(PacketDecoder, GoldenCoarseDelta) {  // ICD 4 compression 1, q = 2
  PacketDecoder d(ApidMap::defaults());
  const DecodeStatus st = d.decode(golden::kGoldenCoarse);
  ASSERT_TRUE(st.ok) << rejectReasonName(st.reason);
  const SciencePacket& p = d.science();
  EXPECT_EQ(p.header.apid, 0x201);
  EXPECT_EQ(p.header.sequenceCount, 16383);
  EXPECT_EQ(p.t0, 184'000'000);  // 1325419168 s TAI = TT2000 0.184 s
  EXPECT_EQ(p.spacecraft, 2);
  EXPECT_EQ(p.rate, BitRate::kHbr);
  EXPECT_EQ(p.compression, Compression::kCoarseDelta12);
  EXPECT_EQ(p.shift, 2);
  EXPECT_EQ(p.n, 3);
  EXPECT_EQ(p.counts[0], (std::vector<std::uint16_t>{1000, 1012, 996}));  // +3*4, -4*4
  EXPECT_EQ(p.counts[1], (std::vector<std::uint16_t>{2000, 2000, 2000}));
  EXPECT_EQ(p.counts[2], (std::vector<std::uint16_t>{3000, 11188, 2996}));  // +2047*4, -2048*4
  EXPECT_EQ(p.flags, (std::vector<QualityFlags>{0, kSlewLimited | kSlewLimitedZ,
                                                kSlewLimited | kSlewLimitedZ}));
}

TEST(PacketDecoder, GoldenRaw) {  // ICD 4 compression 2
  PacketDecoder d(ApidMap::defaults());
  const DecodeStatus st = d.decode(golden::kGoldenRaw);
  ASSERT_TRUE(st.ok) << rejectReasonName(st.reason);
  const SciencePacket& p = d.science();
  EXPECT_EQ(p.header.apid, 0x401);
  EXPECT_EQ(p.spacecraft, 4);
  EXPECT_EQ(p.compression, Compression::kRaw16);
  EXPECT_EQ(p.t0, 1'184'000'000 + 15259);  // fine = 1 tick = 15258.79 ns
  EXPECT_EQ(p.counts[0], (std::vector<std::uint16_t>{0x0000, 0x1234}));
  EXPECT_EQ(p.counts[1], (std::vector<std::uint16_t>{0xFFFF, 0x8000}));
  EXPECT_EQ(p.counts[2], (std::vector<std::uint16_t>{0x0001, 0xFFFE}));
  EXPECT_EQ(p.flags,
            (std::vector<QualityFlags>{kAdcSaturated | kAdcSaturatedX | kAdcSaturatedY, 0}));
}

TEST(PacketDecoder, GoldenSunPulseAndAttitude) {  // ICD 5, 6
  PacketDecoder d(ApidMap::defaults());
  DecodeStatus st = d.decode(golden::kGoldenSunPulse);
  ASSERT_TRUE(st.ok);
  EXPECT_EQ(st.kind, PacketKind::kSunPulse);
  EXPECT_EQ(d.sunPulse().header.sequenceCount, 77);
  EXPECT_EQ(d.sunPulse().time, 2'434'000'000);  // 1325419170.25 s TAI
  EXPECT_EQ(d.sunPulse().spacecraft, 1);
  EXPECT_EQ(d.sunPulse().spinPeriodUs, 4'000'000u);
  st = d.decode(golden::kGoldenAttitude);
  ASSERT_TRUE(st.ok);
  EXPECT_EQ(st.kind, PacketKind::kAttitude);
  EXPECT_EQ(d.attitude().time, 3'184'000'000);
  EXPECT_EQ(d.attitude().raDeg, 123.5);
  EXPECT_EQ(d.attitude().decDeg, -45.25);
}

TEST(PacketDecoder, EncoderReproducesGoldenBytes) {
  // The C++ encoder and the independent Python generator agree octet for octet.
  const std::vector<std::uint16_t> x{32768, 32769, 32768, 34815}, y{4096, 4096, 4101, 2053},
      z{65535, 65534, 65532, 65529};
  ScienceHeader h;
  h.apid = 0x101;
  h.sequenceCount = 5;
  h.t0 = 643212684000000;
  h.spacecraft = 1;
  EXPECT_EQ(encodeSciencePacket(h, {x, y, z}), golden::kGoldenDelta12);
  EXPECT_EQ(encodeSunPulsePacket(0x102, 77, 2'434'000'000, 1, 4'000'000), golden::kGoldenSunPulse);
  EXPECT_EQ(encodeAttitudePacket(0x103, 9, 3'184'000'000, 1, 123.5, -45.25),
            golden::kGoldenAttitude);
}

// ICD 10: the FGM vector packet of tests/data/make_golden.py, bit for bit. The expected bits are
// struct's binary32 of the generator's values (make_golden.py --fgm-bits).
TEST(PacketDecoder, GoldenFgm) {
  PacketDecoder d(ApidMap::defaults());
  const DecodeStatus st = d.decode(golden::kGoldenFgm);
  ASSERT_TRUE(st.ok) << rejectReasonName(st.reason);
  EXPECT_EQ(st.kind, PacketKind::kFgm);
  const FgmPacket& f = d.fgm();
  EXPECT_EQ(f.header.apid, 0x304);
  EXPECT_EQ(f.header.sequenceCount, 42);
  EXPECT_EQ(f.time, 4'309'000'000);  // 1325419172.125 s TAI
  EXPECT_EQ(f.spacecraft, 3);
  EXPECT_EQ(f.periodUs, 44643u);
  ASSERT_EQ(f.n, 3);
  ASSERT_EQ(f.b.size(), 3u);
  const std::uint32_t bits[3][3] = {{0x3FC00000, 0xC0100000, 0x46EA6000},
                                    {0x7FC00000, 0x00000000, 0x80000000},
                                    {0x000116C2, 0x42F6E979, 0xFF7FFFFF}};
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(std::bit_cast<std::uint32_t>(f.b[k][c]), bits[k][c]) << k << " " << c;
  EXPECT_EQ(f.b[0][2], 30000.0f);
  EXPECT_EQ(f.invalidVectors, 1);  // the NaN one
  EXPECT_FALSE(FgmPacket::valid(f.b[1]));
  EXPECT_TRUE(FgmPacket::valid(f.b[2]));
  EXPECT_EQ(f.vectorTime(2), 4'309'000'000 + 2 * 44'643'000);
  // The encoder writes the same octets.
  EXPECT_EQ(encodeFgmPacket(0x304, 42, 4'309'000'000, 3, 44643, f.b), golden::kGoldenFgm);
}

// ICD 10 corrupt packets (section 8): each rejected whole with one reason.
TEST(PacketDecoderRejects, Fgm) {
  PacketDecoder d(ApidMap::defaults());
  auto reason = [&](const std::vector<std::uint8_t>& p) {
    const DecodeStatus st = d.decode(p);
    EXPECT_FALSE(st.ok);
    return st.reason;
  };
  EXPECT_EQ(reason(golden::kGoldenFgmPeriod0), RejectReason::kField);
  EXPECT_EQ(reason(golden::kGoldenFgmN0), RejectReason::kCountRange);
  EXPECT_EQ(reason(golden::kGoldenFgmN2049), RejectReason::kCountRange);
  EXPECT_EQ(reason(golden::kGoldenFgmShort), RejectReason::kBlockLength);
  EXPECT_EQ(reason(golden::kGoldenFgmSc5), RejectReason::kSpacecraft);
  // One octet more than 12 n: the vectors do not fill the packet as n says.
  auto longer = golden::kGoldenFgm;
  longer.insert(longer.end() - 2, 0x00);
  longer[5] = static_cast<std::uint8_t>(longer[5] + 1);
  EXPECT_EQ(reason(withCrc(longer)), RejectReason::kBlockLength);
  // Shorter than the fixed fields: a length error.
  const std::vector<std::uint8_t> stub(golden::kGoldenFgm.begin(), golden::kGoldenFgm.begin() + 18);
  auto cut = stub;
  cut.push_back(0);
  cut.push_back(0);
  cut[4] = 0;
  cut[5] = static_cast<std::uint8_t>(cut.size() - 7);
  EXPECT_EQ(reason(withCrc(cut)), RejectReason::kLength);
  // An FGM packet on a science APID, and a science packet on the FGM APID: the kind.
  auto onScience = golden::kGoldenFgm;
  onScience[1] = 0x01;  // APID 0x301
  EXPECT_EQ(reason(withCrc(onScience)), RejectReason::kKind);
  // Damaged in transit: the CRC.
  auto flipped = golden::kGoldenFgm;
  flipped[30] ^= 0x10;
  EXPECT_EQ(reason(flipped), RejectReason::kCrc);
  EXPECT_THROW(encodeFgmPacket(0x304, 0, 0, 3, 0, std::vector<std::array<float, 3>>(1)),
               std::invalid_argument);
  EXPECT_THROW(encodeFgmPacket(0x304, 0, 0, 3, 1, std::vector<std::array<float, 3>>(2049)),
               std::invalid_argument);
}

// ---- One test per rejection reason (ICD 8) ----

RejectReason rejectionOf(const std::vector<std::uint8_t>& bytes,
                         ApidMap map = ApidMap::defaults()) {
  PacketDecoder d(std::move(map));
  const DecodeStatus st = d.decode(bytes);
  EXPECT_FALSE(st.ok);
  return st.reason;
}

TEST(PacketDecoderRejects, Crc) {
  auto p = golden::kGoldenDelta12;
  p[20] ^= 0x01;
  EXPECT_EQ(rejectionOf(p), RejectReason::kCrc);
}

TEST(PacketDecoderRejects, Length) {
  auto p = golden::kGoldenDelta12;
  EXPECT_EQ(rejectionOf(std::vector<std::uint8_t>(p.begin(), p.begin() + 5)),
            RejectReason::kLength);
  p.push_back(0);  // one octet more than the length field says
  EXPECT_EQ(rejectionOf(p), RejectReason::kLength);
  // A sun pulse whose length field and CRC are consistent but which is one octet too long.
  auto s = golden::kGoldenSunPulse;
  s.insert(s.end() - 2, 0x00);
  s[5] = static_cast<std::uint8_t>(s[5] + 1);
  EXPECT_EQ(rejectionOf(withCrc(s)), RejectReason::kLength);
}

TEST(PacketDecoderRejects, Header) {
  auto p = golden::kGoldenDelta12;
  p[0] |= 0x20;  // version 1
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kHeader);
  p = golden::kGoldenDelta12;
  p[2] &= 0x7F;  // sequence flags 1 (first segment)
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kHeader);
}

// checkFraming (staffd's input threads, issue 19) gives decode()'s own verdict whenever that
// verdict is one of the framing checks, and passes every packet decode() gets beyond them: random
// damage to the golden packets and random garbage (fixed seed).
TEST(PacketDecoderRejects, CheckFramingAgreesWithDecode) {
  std::mt19937 rng(1919);
  const std::vector<std::vector<std::uint8_t>> golden = {
      {golden::kGoldenDelta12.begin(), golden::kGoldenDelta12.end()},
      {golden::kGoldenSunPulse.begin(), golden::kGoldenSunPulse.end()}};
  int framed = 0, rejected = 0;
  for (int i = 0; i < 20000; ++i) {
    std::vector<std::uint8_t> p = golden[static_cast<std::size_t>(i) % golden.size()];
    switch (i % 4) {
      case 0:
        p[rng() % p.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;  // one bit
      case 1:
        p.resize(rng() % (p.size() + 3));
        break;  // cut or padded
      case 2:
        p = withCrc(p);
        p[rng() % 6] = static_cast<std::uint8_t>(rng());
        p = withCrc(p);
        break;  // header
      default:
        p.assign(rng() % 40, 0);
        for (auto& b : p) b = static_cast<std::uint8_t>(rng());
        break;
    }
    PacketDecoder d(ApidMap::defaults());
    const DecodeStatus st = d.decode(p);
    const auto f = checkFraming(p);
    const bool framingReason =
        !st.ok && (st.reason == RejectReason::kLength || st.reason == RejectReason::kHeader ||
                   st.reason == RejectReason::kCrc);
    if (f) {
      ++rejected;
      ASSERT_FALSE(st.ok) << i;
      ASSERT_EQ(*f, st.reason) << i;
    } else {
      ++framed;
      // Beyond the framing, a length rejection is the kind's own size (a sun pulse that is not 20
      // octets).
      if (framingReason) {
        ASSERT_EQ(st.reason, RejectReason::kLength) << i;
      }
    }
  }
  EXPECT_GT(framed, 1000);
  EXPECT_GT(rejected, 1000);
  EXPECT_EQ(checkFraming(golden[0]), std::nullopt);
  EXPECT_EQ(checkFraming({}), RejectReason::kLength);
}

TEST(PacketDecoderRejects, Kind) {
  auto p = golden::kGoldenDelta12;
  p[12] = 0x07;  // unknown kind
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kKind);
  p[12] = 0x02;  // a known kind, but the APID carries science
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kKind);
}

TEST(PacketDecoderRejects, Spacecraft) {
  auto p = golden::kGoldenDelta12;
  p[13] = 5;
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kSpacecraft);
  p[13] = 2;  // a valid spacecraft, but APID 0x101 belongs to SC1
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kSpacecraft);
}

TEST(PacketDecoderRejects, Apid) {
  ApidMap onlySc4;
  onlySc4.set(0x401, {4, PacketKind::kScience});
  EXPECT_EQ(rejectionOf(golden::kGoldenDelta12, onlySc4), RejectReason::kApid);
}

TEST(PacketDecoderRejects, CountRange) {
  auto p = golden::kGoldenRaw;
  p[17] = 0;  // n = 0
  p[18] = 0;
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kCountRange);
  p[17] = 0x10;  // n = 4097
  p[18] = 0x01;
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kCountRange);
}

TEST(PacketDecoderRejects, BlockLength) {
  auto p = golden::kGoldenRaw;
  p[18] = 3;  // n = 3 but the blocks hold 2 samples each
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kBlockLength);
}

TEST(PacketDecoderRejects, DecodedRange) {
  // x = 65535 followed by a delta of +1 leaves the count range.
  const std::vector<std::uint16_t> x{65535, 65535}, y{1, 1}, z{1, 1};
  ScienceHeader h;
  h.apid = 0x101;
  auto p = encodeSciencePacket(h, {x, y, z});
  // x block: 2 octets of first word, then the 12-bit delta 0x000 -> 0x001.
  p[19 + 2] = 0x00;
  p[19 + 3] = 0x10;
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kDecodedRange);
}

TEST(PacketDecoderRejects, Field) {
  auto p = golden::kGoldenDelta12;
  p[14] = 2;  // rate 2
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kField);
  p = golden::kGoldenDelta12;
  p[15] = 3;  // compression 3
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kField);
  p = golden::kGoldenDelta12;
  p[16] = 1;  // shift given for compression 0
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kField);
  p = golden::kGoldenCoarse;
  p[16] = 5;  // shift 5
  EXPECT_EQ(rejectionOf(withCrc(p)), RejectReason::kField);
  auto a = golden::kGoldenAttitude;
  a[22] = 0x7F;  // declination
  a[23] = 0xF0;  // (0x7FF0A0... is not a number)
  EXPECT_EQ(rejectionOf(withCrc(a)), RejectReason::kField);
}

TEST(PacketDecoder, NonZeroPaddingIsAcceptedAndReported) {
  auto p = golden::kGoldenDelta12;
  p[25] = 0xF1;  // x block's last octet: pad nibble 0001
  PacketDecoder d(ApidMap::defaults());
  const DecodeStatus st = d.decode(withCrc(p));
  ASSERT_TRUE(st.ok);
  EXPECT_TRUE(st.nonzeroPadding);
  EXPECT_EQ(d.science().counts[0][3], 34815);
}

// ---- Fast paths against the slow references of tests/telemetry/ReferenceDecoder.hpp ----

TEST(Crc16, TableDrivenEqualsBitwiseReference) {  // ICD 7
  std::mt19937 rng(16);
  std::vector<std::uint8_t> data(5000);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  for (std::size_t len : {0u, 1u, 2u, 7u, 8u, 9u, 63u, 64u, 1000u, 4999u, 5000u}) {
    const std::span<const std::uint8_t> s(data.data(), len);
    EXPECT_EQ(crc16CcittFalse(s), reference::crc16Bitwise(s)) << len;
  }
  // Eight octets per step: every length and start offset around the group size, any start value.
  for (std::size_t start = 0; start < 9; ++start)
    for (std::size_t len = 0; len <= 40; ++len) {
      const std::span<const std::uint8_t> s(data.data() + start, len);
      ASSERT_EQ(crc16CcittFalse(s), reference::crc16Bitwise(s)) << start << " " << len;
      ASSERT_EQ(crc16CcittFalse(s, 0x1D0F), reference::crc16Bitwise(s, 0x1D0F)) << start;
    }
  // Continuing from a previous value equals one pass over the whole.
  const std::span<const std::uint8_t> all(data);
  EXPECT_EQ(crc16CcittFalse(all.subspan(1234), crc16CcittFalse(all.first(1234))),
            crc16CcittFalse(all));
}

// Random blocks (any bit pattern, so also out-of-range and non-zero padding cases) decode exactly
// as the bitwise reference says, for every compression mode and odd and even n (ICD 4).
TEST(PacketDecoder, BlocksEqualBitwiseReference) {
  std::mt19937 rng(4);
  SciencePacket out;
  int decodedRange = 0, ok = 0, padding = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const auto c = static_cast<Compression>(trial % 3);
    const int q = c == Compression::kCoarseDelta12 ? 1 + trial % 4 : 0;
    const int n =
        trial % 5 == 0 ? 1 + static_cast<int>(rng() % 4096) : 1 + static_cast<int>(rng() % 40);
    std::vector<std::uint8_t> blocks(3 * blockSize(c, n));
    // Small deltas most of the time so that many blocks stay in range; raw bytes otherwise.
    const bool small = trial % 2 == 0;
    for (auto& b : blocks) b = static_cast<std::uint8_t>(rng());
    if (small && c != Compression::kRaw16) {
      std::vector<std::uint8_t> enc;
      for (int comp = 0; comp < 3; ++comp) {
        std::vector<std::uint16_t> x(static_cast<std::size_t>(n));
        std::int32_t v = 20000 + static_cast<std::int32_t>(rng() % 20000);
        for (auto& s : x) {
          v = std::clamp(v + static_cast<std::int32_t>(rng() % 9000) - 4500, 0, 65535);
          s = static_cast<std::uint16_t>(v);
        }
        encodeDeltaBlock(x, q, enc, nullptr);
      }
      if (rng() % 4 == 0)
        enc.back() |= 0x0F;  // non-zero pad nibble when the last octet is half used
      blocks = enc;
    }
    const reference::Blocks ref = reference::decodeBlocks(blocks, c, q, n);
    ASSERT_TRUE(ref.blockLengthOk);
    const DecodeStatus st = decodeScienceBlocks(blocks, c, q, n, out);
    if (!ref.inRange) {
      ASSERT_FALSE(st.ok) << trial;
      EXPECT_EQ(st.reason, RejectReason::kDecodedRange) << trial;
      ++decodedRange;
      continue;
    }
    ASSERT_TRUE(st.ok) << trial << " " << rejectReasonName(st.reason);
    ++ok;
    padding += st.nonzeroPadding ? 1 : 0;
    EXPECT_EQ(st.nonzeroPadding, ref.nonzeroPadding) << trial;
    EXPECT_EQ(out.flags, ref.flags) << trial;
    for (int comp = 0; comp < 3; ++comp) {
      ASSERT_EQ(out.counts[comp].size(), static_cast<std::size_t>(n));
      for (int k = 0; k < n; ++k)
        ASSERT_EQ(out.counts[comp][k], ref.counts[comp][k]) << trial << " " << k;
    }
  }
  // The random cases reached each verdict (otherwise the test would prove little).
  EXPECT_GT(ok, 100);
  EXPECT_GT(decodedRange, 50);
  EXPECT_GT(padding, 10);
}

}  // namespace
}  // namespace staff::telemetry
