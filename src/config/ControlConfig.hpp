// The control endpoint's settings (staffd.control): where `staff control` reaches the daemon, and
// its CURVE (the server itself: net/ControlServer.hpp).
#pragma once

#include <string>

#include "config/CurveServerConfig.hpp"

namespace staff::v1 {
class ControlConfig;
}

namespace staff::transport {

struct ControlConfig {
  std::string endpoint;     // REP bind endpoint (tcp:// or ipc://); empty: no control socket
  CurveServerConfig curve;  // enabled: CURVE server, clients on its allow-list only

  bool enabled() const { return !endpoint.empty(); }
  void validate() const;  // throws core::ConfigError naming control.<field>
  // Reads the CURVE key files; throws core::ConfigError naming control.<field>.
  static ControlConfig fromProto(const v1::ControlConfig& proto);
};

}  // namespace staff::transport
