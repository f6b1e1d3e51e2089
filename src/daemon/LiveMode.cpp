// staffd's live mode (LiveMode.hpp).
#include "daemon/LiveMode.hpp"

#include "net/ZmqPacketSource.hpp"

namespace staff::transport {

void LiveMode::openSources(const DaemonConfig& config, Metrics& metrics, Logger& log) {
  (void)log;
  for (const auto& in : config.inputs) {
    auto src = std::make_unique<ZmqPacketSource>(in, &metrics);
    inputEndpoints_.push_back(src->endpoint());
    sources_.push_back(std::move(src));
  }
}

}  // namespace staff::transport
