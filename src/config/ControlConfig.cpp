// ControlConfig: checks and the mapping from staffd.control.
#include "config/ControlConfig.hpp"

#include "core/Error.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {

void ControlConfig::validate() const {
  if (endpoint.empty()) {
    if (curve.enabled)
      throw core::ConfigError(
          "control.curve", "is set but control.endpoint is not",
          "give control.endpoint (e.g. \"tcp://127.0.0.1:5557\") or remove curve");
    return;
  }
  if (endpoint.rfind("tcp://", 0) != 0 && endpoint.rfind("ipc://", 0) != 0)
    throw core::ConfigError("control.endpoint",
                            "'" + endpoint + "' is not a tcp:// or ipc:// endpoint",
                            "write e.g. \"tcp://127.0.0.1:5557\" or \"ipc:///run/staff/control\"");
}

ControlConfig ControlConfig::fromProto(const v1::ControlConfig& proto) {
  ControlConfig c;
  c.endpoint = proto.endpoint();
  if (proto.has_curve()) {
    c.curve.secretKeyFile = proto.curve().secret_key_file();
    c.curve.allowedClients = proto.curve().allowed_clients();
    c.curve.load("control.curve");
  }
  c.validate();
  return c;
}

}  // namespace staff::transport
