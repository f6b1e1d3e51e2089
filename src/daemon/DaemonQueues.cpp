// Queue item costs of staffd's hand-overs (DaemonQueues.hpp).
#include "daemon/DaemonQueues.hpp"

namespace staff::transport {

std::size_t scienceItemBytes(std::size_t n) {
  return n * (3 * sizeof(std::uint16_t) + sizeof(core::QualityFlags)) +
         sizeof(telemetry::TrackedScience) + kQueueItemOverhead;
}

std::size_t decodedBytesEstimate(std::span<const std::uint8_t> p, telemetry::PacketKind kind) {
  if (kind == telemetry::PacketKind::kScience && p.size() >= 19)
    return scienceItemBytes(static_cast<std::size_t>((p[17] << 8) | p[18]));
  return kQueueItemOverhead + sizeof(telemetry::FrontEndItem);
}

std::size_t workItemBytes(const WorkItem& w) {
  if (const auto* fe = std::get_if<telemetry::FrontEndItem>(&w.what))
    if (const auto* t = std::get_if<telemetry::TrackedScience>(fe))
      return scienceItemBytes(t->packet.n);
  return kQueueItemOverhead + sizeof(WorkItem);
}

std::uint16_t apidOf(std::span<const std::uint8_t> p) {
  return p.size() >= telemetry::kPrimaryHeaderSize ? telemetry::parsePrimaryHeader(p.data()).apid
                                                   : 0;
}

}  // namespace staff::transport
