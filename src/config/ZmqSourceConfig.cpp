// ZmqSourceConfig: checks and the mapping from staffd.inputs.
#include "config/ZmqSourceConfig.hpp"

#include "core/Error.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {
namespace {

bool supportedTransport(const std::string& e) {
  return e.rfind("tcp://", 0) == 0 || e.rfind("ipc://", 0) == 0;
}

}  // namespace

void ZmqSourceConfig::validate(const std::string& field) const {
  if (!supportedTransport(endpoint))
    throw core::ConfigError(field + ".endpoint",
                            "'" + endpoint + "' is not a tcp:// or ipc:// endpoint",
                            "write e.g. \"tcp://127.0.0.1:5555\" or \"ipc:///run/staff/in\"");
  if (maxMessageBytes == 0 || maxMessageBytes < -1)
    throw core::ConfigError(field + ".max_message_bytes", "must be positive",
                            "leave it unset for 65542 (the largest ICD packet)");
  if (receiveHighWaterMark < 0)
    throw core::ConfigError(field + ".receive_high_water_mark", "must be >= 0",
                            "leave it unset for 1000 (0: no limit)");
  if (kind == SocketKind::kPull && !subscribe.empty())
    throw core::ConfigError(field + ".subscribe", "only a SUB input subscribes",
                            "remove it or set kind: SUB");
  if (curve.enabled && !binds())
    throw core::ConfigError(
        field + ".curve", "CURVE is supported on bound inputs only (staffd is the server)",
        "bind this input (kind: PULL, bind: true) and let the senders connect with the server key");
}

ZmqSourceConfig ZmqSourceConfig::fromProto(const v1::InputConfig& proto, const std::string& field) {
  ZmqSourceConfig c;
  c.endpoint = proto.endpoint();
  c.kind = proto.kind() == v1::InputConfig::SUB ? SocketKind::kSub : SocketKind::kPull;
  if (proto.bind() && proto.connect())
    throw core::ConfigError(field + ".bind", "bind and connect are both set",
                            "set only one of them");
  c.attach = proto.bind() ? Attach::kBind : proto.connect() ? Attach::kConnect : Attach::kDefault;
  c.subscribe = proto.subscribe();
  if (proto.max_message_bytes() != 0)
    c.maxMessageBytes = static_cast<std::int64_t>(proto.max_message_bytes());
  if (proto.has_receive_high_water_mark()) c.receiveHighWaterMark = proto.receive_high_water_mark();
  if (proto.has_curve()) {
    c.curve.secretKeyFile = proto.curve().secret_key_file();
    c.curve.allowedClients = proto.curve().allowed_clients();
    c.curve.load(field + ".curve");
  }
  c.validate(field);
  return c;
}

}  // namespace staff::transport
