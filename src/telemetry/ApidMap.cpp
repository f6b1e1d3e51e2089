// APID map.
#include "telemetry/ApidMap.hpp"

#include <string>

#include "core/Error.hpp"

namespace staff::telemetry {

ApidMap ApidMap::defaults() {
  ApidMap m;
  for (std::uint8_t sc = 1; sc <= 4; ++sc) {
    for (PacketKind k :
         {PacketKind::kScience, PacketKind::kSunPulse, PacketKind::kAttitude, PacketKind::kFgm}) {
      m.set(static_cast<std::uint16_t>(0x100 * sc + static_cast<int>(k)), ApidEntry{sc, k});
    }
  }
  return m;
}

void ApidMap::set(std::uint16_t apid, ApidEntry entry) {
  const std::string field = "apid_map[" + std::to_string(apid) + "]";
  if (apid > 2047)
    throw core::ConfigError(field, "APID above 2047 (11 bits, ICD 2)", "use 0..2047");
  if (entry.spacecraft < 1 || entry.spacecraft > 4)
    throw core::ConfigError(field,
                            "spacecraft " + std::to_string(entry.spacecraft) + " is not 1..4",
                            "give the spacecraft number 1, 2, 3 or 4");
  if (auto other = apidFor(entry.spacecraft, entry.kind); other && *other != apid)
    throw core::ConfigError(field,
                            "spacecraft and kind already mapped to APID " + std::to_string(*other),
                            "give each (spacecraft, kind) exactly one APID");
  entries_[apid] = entry;
}

std::optional<ApidEntry> ApidMap::find(std::uint16_t apid) const {
  auto it = entries_.find(apid);
  if (it == entries_.end()) return std::nullopt;
  return it->second;
}

std::optional<std::uint16_t> ApidMap::apidFor(std::uint8_t spacecraft, PacketKind kind) const {
  for (const auto& [apid, e] : entries_) {
    if (e.spacecraft == spacecraft && e.kind == kind) return apid;
  }
  return std::nullopt;
}

}  // namespace staff::telemetry
