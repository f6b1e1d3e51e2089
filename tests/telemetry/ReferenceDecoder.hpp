// Slow, obviously correct reference for the fast paths of telemetry/PacketDecoder and Crc16:
// science component blocks read bit by bit (ICD 4) and a bitwise CRC (ICD 7). Used by the unit
// tests and the fuzzers to check the fast code against the ICD text.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/QualityFlags.hpp"
#include "telemetry/Packets.hpp"

namespace staff::telemetry::reference {

// CRC-16/CCITT-FALSE one bit at a time, straight from ICD 7.
inline std::uint16_t crc16Bitwise(std::span<const std::uint8_t> data, std::uint16_t crc = 0xFFFF) {
  for (const std::uint8_t byte : data) {
    crc = static_cast<std::uint16_t>(crc ^ (byte << 8));
    for (int b = 0; b < 8; ++b) {
      crc = static_cast<std::uint16_t>((crc & 0x8000) != 0 ? (crc << 1) ^ 0x1021 : crc << 1);
    }
  }
  return crc;
}

// Reads a big-endian bit string, bit 0 = most significant bit of the first octet (ICD conventions).
class BitReader {
 public:
  explicit BitReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::uint32_t read(int bits) {
    std::uint32_t v = 0;
    for (int i = 0; i < bits; ++i, ++pos_) {
      const unsigned bit = (bytes_[pos_ / 8] >> (7 - pos_ % 8)) & 1u;
      v = (v << 1) | bit;
    }
    return v;
  }
  std::size_t position() const { return pos_; }

 private:
  std::span<const std::uint8_t> bytes_;  // the bit string
  std::size_t pos_ = 0;                  // next bit to read
};

struct Blocks {
  bool blockLengthOk = false;                       // the blocks fill the span exactly as n says
  bool inRange = true;                              // every decoded count within 0..65535
  bool nonzeroPadding = false;                      // a half-used last octet had non-zero pad bits
  std::array<std::vector<std::int64_t>, 3> counts;  // decoded counts (may leave the range)
  std::vector<core::QualityFlags> flags;            // per vector sample
};

// Decodes the three component blocks of a science packet with compression c, shift q, n samples.
inline Blocks decodeBlocks(std::span<const std::uint8_t> blocks, Compression c, int q, int n) {
  Blocks out;
  // Block size from the ICD text: 16 bits per sample (raw), or a 16-bit word and n-1 12-bit deltas
  // rounded up to whole octets.
  const std::size_t bits = c == Compression::kRaw16 ? 16 * static_cast<std::size_t>(n)
                                                    : 16 + 12 * static_cast<std::size_t>(n - 1);
  const std::size_t octets = (bits + 7) / 8;
  if (blocks.size() != 3 * octets) return out;
  out.blockLengthOk = true;
  out.flags.assign(static_cast<std::size_t>(n), 0);
  const std::int64_t unit = c == Compression::kCoarseDelta12 ? (std::int64_t{1} << q) : 1;
  constexpr core::QualityFlags kSlew[3] = {core::kSlewLimitedX, core::kSlewLimitedY,
                                           core::kSlewLimitedZ};
  constexpr core::QualityFlags kSat[3] = {core::kAdcSaturatedX, core::kAdcSaturatedY,
                                          core::kAdcSaturatedZ};
  for (int comp = 0; comp < 3; ++comp) {
    BitReader r(blocks.subspan(static_cast<std::size_t>(comp) * octets, octets));
    auto& s = out.counts[comp];
    for (int k = 0; k < n; ++k) {
      std::int64_t value = 0;
      if (c == Compression::kRaw16 || k == 0) {
        value = r.read(16);
      } else {
        std::int64_t d = r.read(12);
        if (d >= 2048) d -= 4096;  // two's complement
        if (d == -2048 || d == 2047) out.flags[k] |= core::kSlewLimited | kSlew[comp];
        value = s.back() + d * unit;
      }
      s.push_back(value);
      if (value < 0 || value > 65535) out.inRange = false;
      if (value == 0 || value == 65535) out.flags[k] |= core::kAdcSaturated | kSat[comp];
    }
    if (r.position() < octets * 8 && r.read(static_cast<int>(octets * 8 - r.position())) != 0) {
      out.nonzeroPadding = true;
    }
  }
  return out;
}

}  // namespace staff::telemetry::reference
