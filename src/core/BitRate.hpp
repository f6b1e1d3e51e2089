// Telemetry bit rates of STAFF-SC (ICD 4): NBR 25 samples/s behind a 10 Hz filter, HBR 450/s, 180
// Hz.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace staff::core {

enum class BitRate : std::uint8_t { kNbr = 0, kHbr = 1 };

inline constexpr std::int64_t sampleRateHz(BitRate r) {
  return r == BitRate::kNbr ? 25 : 450;
}
inline constexpr std::string_view bitRateName(BitRate r) {
  return r == BitRate::kNbr ? "nbr" : "hbr";
}
inline constexpr std::optional<BitRate> parseBitRate(std::string_view s) {
  if (s == "nbr") return BitRate::kNbr;
  if (s == "hbr") return BitRate::kHbr;
  return std::nullopt;
}

}  // namespace staff::core
