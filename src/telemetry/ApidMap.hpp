// APID map: which spacecraft and packet kind each APID carries (ICD 2: "from configuration").
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>

#include "telemetry/Packets.hpp"

namespace staff::telemetry {

struct ApidEntry {
  std::uint8_t spacecraft = 0;  // 1..4
  PacketKind kind = PacketKind::kScience;
};

class ApidMap {
 public:
  ApidMap() = default;

  // The project's default assignment (docs/icd.md): APID = 0x100 * spacecraft + kind, so
  // 0x101 = SC1 science, 0x102 = SC1 sun pulse, 0x103 = SC1 attitude, 0x104 = SC1 FGM (ICD 10),
  // ... 0x404 = SC4 FGM.
  static ApidMap defaults();

  // Adds or replaces an entry; throws core::ConfigError for an APID above 2047, a spacecraft
  // outside 1..4 or a (spacecraft, kind) pair already given to another APID.
  void set(std::uint16_t apid, ApidEntry entry);
  std::optional<ApidEntry> find(std::uint16_t apid) const;
  // The APID configured for a spacecraft and kind, if any.
  std::optional<std::uint16_t> apidFor(std::uint8_t spacecraft, PacketKind kind) const;
  const std::unordered_map<std::uint16_t, ApidEntry>& entries() const { return entries_; }

 private:
  std::unordered_map<std::uint16_t, ApidEntry> entries_;  // APID -> what it carries
};

}  // namespace staff::telemetry
