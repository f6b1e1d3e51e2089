// CRC-16/CCITT-FALSE (ICD 7): poly 0x1021, init 0xFFFF, no reflection, no final XOR; check 0x29B1.
#pragma once

#include <cstdint>
#include <span>

namespace staff::telemetry {

inline constexpr std::uint16_t kCrcInit = 0xFFFF;

// CRC of `data`, continuing from `crc` (kCrcInit for a fresh computation).
std::uint16_t crc16CcittFalse(std::span<const std::uint8_t> data, std::uint16_t crc = kCrcInit);

}  // namespace staff::telemetry
