// CRC-16/CCITT-FALSE (ICD 7): poly 0x1021, init 0xFFFF, no reflection, no final XOR; check 0x29B1.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace staff::telemetry {

inline constexpr std::uint16_t kCrcInit = 0xFFFF;

// CRC of `data`, continuing from `crc` (kCrcInit for a fresh computation).
std::uint16_t crc16CcittFalse(std::span<const std::uint8_t> data, std::uint16_t crc = kCrcInit);

// Running CRCs: out[k] = crc16CcittFalse(data.first(k + 1), crc) for every k (out has data.size()).
void crc16Running(std::span<const std::uint8_t> data, std::uint16_t crc, std::uint16_t* out);

// The CRC register `crc` after `n` zero octets: crc * x^(8 n) mod the generator, in O(log n).
// The register is linear in its start value, so with running CRCs R[i] (of octets [0, i), started
// from any value) the CRC of octets [a, b) is crc16AfterZeros(kCrcInit ^ R[a], b - a) ^ R[b]:
// the CRC of any span of a buffer in constant time (RawFileReader's resynchronisation).
std::uint16_t crc16AfterZeros(std::uint16_t crc, std::size_t n);

}  // namespace staff::telemetry
