// Packet decoder (ICD 2-8, 10). Checks run in a fixed order so each rejection has one reason:
// length/header -> length field -> CRC -> APID -> kind -> spacecraft -> kind-specific fields.
#include "telemetry/PacketDecoder.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include "telemetry/Crc16.hpp"

namespace staff::telemetry {
namespace {

using core::QualityFlags;

constexpr std::array<QualityFlags, 3> kSlewBits{core::kSlewLimitedX, core::kSlewLimitedY,
                                                core::kSlewLimitedZ};
constexpr std::array<QualityFlags, 3> kSatBits{core::kAdcSaturatedX, core::kAdcSaturatedY,
                                               core::kAdcSaturatedZ};

DecodeStatus reject(RejectReason r) {
  return DecodeStatus{false, PacketKind::kScience, r, false};
}

inline QualityFlags saturationFlag(std::int32_t s, QualityFlags bit) {
  return (s == 0 || s == 65535) ? (bit | core::kAdcSaturated) : 0u;
}
inline QualityFlags slewFlag(std::int32_t d, QualityFlags bit) {
  return (d == -2048 || d == 2047) ? (bit | core::kSlewLimited) : 0u;
}

// One delta-compressed block: first word, then n-1 12-bit two's-complement deltas, two per three
// octets, MSB first (ICD 4). `p` points at exactly blockSize(c, n) octets.
bool decodeDeltaBlock(const std::uint8_t* p, int n, int shift, std::uint16_t* out,
                      QualityFlags* flags, QualityFlags slewBit, QualityFlags satBit,
                      bool& nonzeroPad) {
  std::int32_t s = readBe16(p);
  p += 2;
  out[0] = static_cast<std::uint16_t>(s);
  flags[0] |= saturationFlag(s, satBit);
  bool inRange = true;
  int k = 1;
  for (; k + 1 < n; k += 2) {
    const std::uint32_t b =
        (static_cast<std::uint32_t>(p[0]) << 16) | (static_cast<std::uint32_t>(p[1]) << 8) | p[2];
    p += 3;
    const std::int32_t d1 = static_cast<std::int32_t>(b << 8) >> 20;
    const std::int32_t d2 = static_cast<std::int32_t>(b << 20) >> 20;
    s += d1 * (1 << shift);
    inRange &= static_cast<std::uint32_t>(s) <= 65535u;
    out[k] = static_cast<std::uint16_t>(s);
    flags[k] |= slewFlag(d1, slewBit) | saturationFlag(s, satBit);
    s += d2 * (1 << shift);
    inRange &= static_cast<std::uint32_t>(s) <= 65535u;
    out[k + 1] = static_cast<std::uint16_t>(s);
    flags[k + 1] |= slewFlag(d2, slewBit) | saturationFlag(s, satBit);
  }
  if (k < n) {  // one delta left: 12 bits in two octets, the last four bits are padding
    const std::uint32_t b = (static_cast<std::uint32_t>(p[0]) << 8) | p[1];
    const std::int32_t d = static_cast<std::int32_t>(b << 16) >> 20;
    nonzeroPad |= (b & 0xF) != 0;
    s += d * (1 << shift);
    inRange &= static_cast<std::uint32_t>(s) <= 65535u;
    out[k] = static_cast<std::uint16_t>(s);
    flags[k] |= slewFlag(d, slewBit) | saturationFlag(s, satBit);
  }
  return inRange;
}

void decodeRawBlock(const std::uint8_t* p, int n, std::uint16_t* out, QualityFlags* flags,
                    QualityFlags satBit) {
  for (int k = 0; k < n; ++k) {
    const std::uint16_t s = readBe16(p + 2 * k);
    out[k] = s;
    flags[k] |= saturationFlag(s, satBit);
  }
}

core::CucTime readCuc(const std::uint8_t* p) {
  return core::CucTime{readBe32(p), readBe16(p + 4)};
}

double readBeDouble(const std::uint8_t* p) {
  std::uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u = (u << 8) | p[i];
  return std::bit_cast<double>(u);
}

float readBeFloat(const std::uint8_t* p) {
  return std::bit_cast<float>(readBe32(p));
}

}  // namespace

PrimaryHeader parsePrimaryHeader(const std::uint8_t* p) {
  PrimaryHeader h;
  const std::uint16_t w0 = readBe16(p);
  const std::uint16_t w1 = readBe16(p + 2);
  h.version = static_cast<std::uint8_t>(w0 >> 13);
  h.type = static_cast<std::uint8_t>((w0 >> 12) & 1);
  h.secondaryHeader = ((w0 >> 11) & 1) != 0;
  h.apid = static_cast<std::uint16_t>(w0 & 0x7FF);
  h.sequenceFlags = static_cast<std::uint8_t>(w1 >> 14);
  h.sequenceCount = static_cast<std::uint16_t>(w1 & 0x3FFF);
  h.dataLength = readBe16(p + 4);
  return h;
}

bool primaryHeaderFixedFieldsValid(const PrimaryHeader& h) {
  return h.version == 0 && h.type == 0 && h.secondaryHeader && h.sequenceFlags == 3;
}

DecodeStatus decodeScienceBlocks(std::span<const std::uint8_t> blocks, Compression c, int shift,
                                 int n, SciencePacket& out) {
  const std::size_t bs = blockSize(c, n);
  if (blocks.size() != 3 * bs) return reject(RejectReason::kBlockLength);
  for (auto& v : out.counts) v.resize(static_cast<std::size_t>(n));
  out.flags.assign(static_cast<std::size_t>(n), 0u);
  bool inRange = true;
  bool pad = false;
  for (int comp = 0; comp < 3; ++comp) {
    const std::uint8_t* p = blocks.data() + comp * bs;
    if (c == Compression::kRaw16) {
      decodeRawBlock(p, n, out.counts[comp].data(), out.flags.data(), kSatBits[comp]);
    } else {
      inRange &= decodeDeltaBlock(p, n, c == Compression::kCoarseDelta12 ? shift : 0,
                                  out.counts[comp].data(), out.flags.data(), kSlewBits[comp],
                                  kSatBits[comp], pad);
    }
  }
  if (!inRange) return reject(RejectReason::kDecodedRange);
  return DecodeStatus{true, PacketKind::kScience, RejectReason::kCrc, pad};
}

PacketDecoder::PacketDecoder(ApidMap map) : map_(std::move(map)) {
  for (auto& v : science_.counts) v.reserve(kMaxSamplesPerPacket);
  science_.flags.reserve(kMaxSamplesPerPacket);
  fgm_.b.reserve(kMaxFgmVectorsPerPacket);
}

std::optional<RejectReason> checkFraming(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kPrimaryHeaderSize) return RejectReason::kLength;
  const PrimaryHeader h = parsePrimaryHeader(bytes.data());
  if (!primaryHeaderFixedFieldsValid(h)) return RejectReason::kHeader;
  if (h.totalLength() != bytes.size() || bytes.size() < kMinPacketSize)
    return RejectReason::kLength;
  const std::size_t crcAt = bytes.size() - kCrcSize;
  if (crc16CcittFalse(bytes.first(crcAt)) != readBe16(bytes.data() + crcAt))
    return RejectReason::kCrc;
  return std::nullopt;
}

DecodeStatus PacketDecoder::decode(std::span<const std::uint8_t> bytes) {
  if (const auto framing = checkFraming(bytes)) return reject(*framing);
  const PrimaryHeader h = parsePrimaryHeader(bytes.data());
  const auto entry = map_.find(h.apid);
  if (!entry) return reject(RejectReason::kApid);
  const std::uint8_t* d = bytes.data() + kPrimaryHeaderSize;  // packet data field
  const std::uint8_t kindOctet = d[6];
  const std::uint8_t sc = d[7];
  if (kindOctet != static_cast<std::uint8_t>(entry->kind)) return reject(RejectReason::kKind);
  if (sc < 1 || sc > 4 || sc != entry->spacecraft) return reject(RejectReason::kSpacecraft);
  const Common common{h, readCuc(d), sc};
  switch (entry->kind) {
    case PacketKind::kSunPulse:
      return decodeSunPulse(bytes, common);
    case PacketKind::kAttitude:
      return decodeAttitude(bytes, common);
    case PacketKind::kScience:
      return decodeScience(bytes, common);
    case PacketKind::kFgm:
      return decodeFgm(bytes, common);
  }
  return reject(RejectReason::kKind);
}

DecodeStatus PacketDecoder::decodeSunPulse(std::span<const std::uint8_t> bytes, const Common& c) {
  if (bytes.size() != kSunPulsePacketSize) return reject(RejectReason::kLength);
  const std::uint8_t* d = bytes.data() + kPrimaryHeaderSize;
  sunPulse_.header = c.header;
  sunPulse_.cuc = c.cuc;
  sunPulse_.time = core::cucToTt2000(c.cuc);
  sunPulse_.spacecraft = c.spacecraft;
  sunPulse_.spinPeriodUs = readBe32(d + 8);
  if (sunPulse_.spinPeriodUs == 0) return reject(RejectReason::kField);
  return DecodeStatus{true, PacketKind::kSunPulse, RejectReason::kCrc, false};
}

DecodeStatus PacketDecoder::decodeAttitude(std::span<const std::uint8_t> bytes, const Common& c) {
  if (bytes.size() != kAttitudePacketSize) return reject(RejectReason::kLength);
  const std::uint8_t* d = bytes.data() + kPrimaryHeaderSize;
  const double ra = readBeDouble(d + 8);
  const double dec = readBeDouble(d + 16);
  if (!std::isfinite(ra) || !std::isfinite(dec) || dec < -90.0 || dec > 90.0)
    return reject(RejectReason::kField);
  attitude_.header = c.header;
  attitude_.cuc = c.cuc;
  attitude_.time = core::cucToTt2000(c.cuc);
  attitude_.spacecraft = c.spacecraft;
  attitude_.raDeg = ra;
  attitude_.decDeg = dec;
  return DecodeStatus{true, PacketKind::kAttitude, RejectReason::kCrc, false};
}

DecodeStatus PacketDecoder::decodeScience(std::span<const std::uint8_t> bytes, const Common& c) {
  if (bytes.size() < kScienceFixedSize) return reject(RejectReason::kLength);
  const std::uint8_t* d = bytes.data() + kPrimaryHeaderSize;
  const std::size_t crcAt = bytes.size() - kCrcSize;
  const std::uint8_t rate = d[8];
  const std::uint8_t comp = d[9];
  const std::uint8_t shift = d[10];
  const int n = readBe16(d + 11);
  if (rate > 1 || comp > 2) return reject(RejectReason::kField);
  if (comp == 1 ? (shift < 1 || shift > 4) : shift != 0) return reject(RejectReason::kField);
  if (n < 1 || n > kMaxSamplesPerPacket) return reject(RejectReason::kCountRange);
  const auto compression = static_cast<Compression>(comp);
  const std::span<const std::uint8_t> blocks(d + 13, crcAt - kPrimaryHeaderSize - 13);
  DecodeStatus st = decodeScienceBlocks(blocks, compression, shift, n, science_);
  if (!st.ok) return st;
  science_.header = c.header;
  science_.cuc = c.cuc;
  science_.t0 = core::cucToTt2000(c.cuc);
  science_.spacecraft = c.spacecraft;
  science_.rate = static_cast<BitRate>(rate);
  science_.compression = compression;
  science_.shift = shift;
  science_.n = static_cast<std::uint16_t>(n);
  return st;
}

DecodeStatus PacketDecoder::decodeFgm(std::span<const std::uint8_t> bytes, const Common& c) {
  if (bytes.size() < kFgmFixedSize) return reject(RejectReason::kLength);
  const std::uint8_t* d = bytes.data() + kPrimaryHeaderSize;
  const std::size_t crcAt = bytes.size() - kCrcSize;
  const std::uint32_t period = readBe32(d + 8);
  const int n = readBe16(d + 12);
  if (period == 0) return reject(RejectReason::kField);
  if (n < 1 || n > kMaxFgmVectorsPerPacket) return reject(RejectReason::kCountRange);
  if (crcAt - kPrimaryHeaderSize - 14 != 12 * static_cast<std::size_t>(n))
    return reject(RejectReason::kBlockLength);
  fgm_.header = c.header;
  fgm_.cuc = c.cuc;
  fgm_.time = core::cucToTt2000(c.cuc);
  fgm_.spacecraft = c.spacecraft;
  fgm_.periodUs = period;
  fgm_.n = static_cast<std::uint16_t>(n);
  fgm_.b.resize(static_cast<std::size_t>(n));
  fgm_.invalidVectors = 0;
  const std::uint8_t* v = d + 14;
  for (auto& x : fgm_.b) {
    for (int axis = 0; axis < 3; ++axis, v += 4) x[static_cast<std::size_t>(axis)] = readBeFloat(v);
    if (!FgmPacket::valid(x)) ++fgm_.invalidVectors;
  }
  return DecodeStatus{true, PacketKind::kFgm, RejectReason::kCrc, false};
}

}  // namespace staff::telemetry
