// Packet encoder (ICD 2-7).
#include "telemetry/PacketEncoder.hpp"

#include <algorithm>
#include <bit>
#include <stdexcept>

#include "core/Error.hpp"
#include "telemetry/Crc16.hpp"

namespace staff::telemetry {
namespace {

void putBe16(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}
void putBe32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  putBe16(out, v >> 16);
  putBe16(out, v & 0xFFFF);
}
void putBeDouble(std::vector<std::uint8_t>& out, double d) {
  const auto u = std::bit_cast<std::uint64_t>(d);
  for (int i = 7; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
}

// round(diff / 2^q), ties away from zero.
std::int32_t roundedQuotient(std::int32_t diff, int q) {
  if (q == 0) return diff;
  const std::int32_t half = 1 << (q - 1);
  return diff >= 0 ? (diff + half) >> q : -((-diff + half) >> q);
}

}  // namespace

void encodeDeltaBlock(std::span<const std::uint16_t> x, int q, std::vector<std::uint8_t>& out,
                      ComponentReconstruction* rec) {
  STAFF_ASSERT(!x.empty(), "a block has at least one sample");
  if (rec) {
    rec->counts.assign(x.size(), 0);
    rec->slewLimited.assign(x.size(), false);
  }
  std::int32_t r = x[0];
  putBe16(out, x[0]);
  if (rec) rec->counts[0] = x[0];
  std::uint32_t pending = 0;  // a 12-bit delta waiting for its pair
  bool havePending = false;
  const std::int32_t unit = 1 << q;
  for (std::size_t k = 1; k < x.size(); ++k) {
    std::int32_t d =
        std::clamp(roundedQuotient(static_cast<std::int32_t>(x[k]) - r, q), -2048, 2047);
    while (r + d * unit > 65535) --d;
    while (r + d * unit < 0) ++d;
    r += d * unit;
    if (rec) {
      rec->counts[k] = static_cast<std::uint16_t>(r);
      rec->slewLimited[k] = d == -2048 || d == 2047;
    }
    const std::uint32_t bits = static_cast<std::uint32_t>(d) & 0xFFF;
    if (!havePending) {
      pending = bits;
      havePending = true;
    } else {
      const std::uint32_t both = (pending << 12) | bits;
      out.push_back(static_cast<std::uint8_t>(both >> 16));
      out.push_back(static_cast<std::uint8_t>(both >> 8));
      out.push_back(static_cast<std::uint8_t>(both));
      havePending = false;
    }
  }
  if (havePending) {  // half-used last octet, padded with four zero bits
    out.push_back(static_cast<std::uint8_t>(pending >> 4));
    out.push_back(static_cast<std::uint8_t>((pending & 0xF) << 4));
  }
}

void beginPacket(std::vector<std::uint8_t>& out, std::uint16_t apid, std::uint16_t sequenceCount,
                 core::Tt2000Ns time) {
  STAFF_ASSERT(apid <= 2047, "APID has 11 bits");
  const auto cuc = core::tt2000ToCuc(time);
  STAFF_ASSERT(cuc.has_value(), "packet time outside the CUC range");
  out.clear();
  putBe16(out, (1u << 11) | apid);  // version 0, type 0, secondary header 1
  putBe16(out, 0xC000u | (sequenceCount % kSequenceModulus));  // unsegmented
  putBe16(out, 0);                                             // length, filled in by finishPacket
  putBe32(out, cuc->coarse);
  putBe16(out, cuc->fine);
}

void finishPacket(std::vector<std::uint8_t>& out) {
  const std::size_t total = out.size() + kCrcSize;
  STAFF_ASSERT(total <= kMaxPacketSize, "packet larger than the length field allows");
  const std::size_t dataLength = total - kPrimaryHeaderSize - 1;
  out[4] = static_cast<std::uint8_t>(dataLength >> 8);
  out[5] = static_cast<std::uint8_t>(dataLength);
  putBe16(out, crc16CcittFalse(out));
}

std::vector<std::uint8_t> encodeSciencePacket(
    const ScienceHeader& h, const std::array<std::span<const std::uint16_t>, 3>& x,
    std::array<ComponentReconstruction, 3>* rec) {
  const std::size_t n = x[0].size();
  STAFF_ASSERT(n >= 1 && n <= kMaxSamplesPerPacket && x[1].size() == n && x[2].size() == n,
               "science packet needs 1..4096 samples, the same for each component");
  const bool coarse = h.compression == Compression::kCoarseDelta12;
  STAFF_ASSERT(!coarse || (h.shift >= 1 && h.shift <= 4), "coarse delta shift must be 1..4");
  std::vector<std::uint8_t> out;
  out.reserve(kScienceFixedSize + 3 * blockSize(h.compression, static_cast<int>(n)));
  beginPacket(out, h.apid, h.sequenceCount, h.t0);
  out.push_back(static_cast<std::uint8_t>(PacketKind::kScience));
  out.push_back(h.spacecraft);
  out.push_back(static_cast<std::uint8_t>(h.rate));
  out.push_back(static_cast<std::uint8_t>(h.compression));
  out.push_back(coarse ? h.shift : 0);
  putBe16(out, static_cast<std::uint32_t>(n));
  for (int c = 0; c < 3; ++c) {
    ComponentReconstruction* rc = rec ? &(*rec)[c] : nullptr;
    if (h.compression == Compression::kRaw16) {
      for (std::uint16_t v : x[c]) putBe16(out, v);
      if (rc) {
        rc->counts.assign(x[c].begin(), x[c].end());
        rc->slewLimited.assign(n, false);
      }
    } else {
      encodeDeltaBlock(x[c], coarse ? h.shift : 0, out, rc);
    }
  }
  finishPacket(out);
  return out;
}

std::vector<std::uint8_t> encodeSunPulsePacket(std::uint16_t apid, std::uint16_t sequenceCount,
                                               core::Tt2000Ns time, std::uint8_t spacecraft,
                                               std::uint32_t spinPeriodUs) {
  std::vector<std::uint8_t> out;
  out.reserve(kSunPulsePacketSize);
  beginPacket(out, apid, sequenceCount, time);
  out.push_back(static_cast<std::uint8_t>(PacketKind::kSunPulse));
  out.push_back(spacecraft);
  putBe32(out, spinPeriodUs);
  finishPacket(out);
  return out;
}

std::vector<std::uint8_t> encodeAttitudePacket(std::uint16_t apid, std::uint16_t sequenceCount,
                                               core::Tt2000Ns validFrom, std::uint8_t spacecraft,
                                               double raDeg, double decDeg) {
  std::vector<std::uint8_t> out;
  out.reserve(kAttitudePacketSize);
  beginPacket(out, apid, sequenceCount, validFrom);
  out.push_back(static_cast<std::uint8_t>(PacketKind::kAttitude));
  out.push_back(spacecraft);
  putBeDouble(out, raDeg);
  putBeDouble(out, decDeg);
  finishPacket(out);
  return out;
}

std::vector<std::uint8_t> encodeFgmPacket(std::uint16_t apid, std::uint16_t sequenceCount,
                                          core::Tt2000Ns firstVector, std::uint8_t spacecraft,
                                          std::uint32_t periodUs,
                                          std::span<const std::array<float, 3>> b) {
  if (b.empty() || b.size() > static_cast<std::size_t>(kMaxFgmVectorsPerPacket))
    throw std::invalid_argument("encodeFgmPacket: 1..2048 vectors (ICD 10)");
  if (periodUs == 0)
    throw std::invalid_argument("encodeFgmPacket: the sample period must be > 0 (ICD 10)");
  std::vector<std::uint8_t> out;
  out.reserve(kFgmFixedSize + 12 * b.size());
  beginPacket(out, apid, sequenceCount, firstVector);
  out.push_back(static_cast<std::uint8_t>(PacketKind::kFgm));
  out.push_back(spacecraft);
  putBe32(out, periodUs);
  putBe16(out, static_cast<std::uint32_t>(b.size()));
  for (const auto& v : b)
    for (float c : v) putBe32(out, std::bit_cast<std::uint32_t>(c));
  finishPacket(out);
  return out;
}

}  // namespace staff::telemetry
