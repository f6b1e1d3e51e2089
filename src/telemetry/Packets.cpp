// Names of packet kinds and rejection reasons (the names are the metric label values).
#include "telemetry/Packets.hpp"

#include <cmath>

namespace staff::telemetry {
namespace {
constexpr std::array<std::string_view, kRejectReasonCount> kReasonNames{
    "crc",           "length",    "kind", "spacecraft", "apid",  "count_range", "block_length",
    "decoded_range", "duplicate", "late", "header",     "field", "time_outlier"};
}

std::string_view packetKindName(PacketKind k) {
  switch (k) {
    case PacketKind::kScience:
      return "science";
    case PacketKind::kSunPulse:
      return "sun_pulse";
    case PacketKind::kAttitude:
      return "attitude";
    case PacketKind::kFgm:
      return "fgm";
  }
  return "unknown";
}

bool FgmPacket::valid(const std::array<float, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

std::string_view rejectReasonName(RejectReason r) {
  return kReasonNames[static_cast<std::size_t>(r)];
}

std::optional<RejectReason> parseRejectReason(std::string_view name) {
  for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
    if (kReasonNames[i] == name) return static_cast<RejectReason>(i);
  }
  return std::nullopt;
}

}  // namespace staff::telemetry
