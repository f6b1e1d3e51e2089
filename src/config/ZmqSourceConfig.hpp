// The settings of one live input socket (staffd.inputs): endpoint, PULL or SUB, bind or connect,
// limits, CURVE. Read by the configuration without any socket (net/ZmqPacketSource.hpp has it).
#pragma once

#include <cstdint>
#include <string>

#include "config/CurveServerConfig.hpp"

namespace staff::v1 {
class InputConfig;
}

namespace staff::transport {

enum class SocketKind : std::uint8_t { kPull, kSub };
enum class Attach : std::uint8_t {
  kDefault,
  kBind,
  kConnect
};  // default: PULL binds, SUB connects

struct ZmqSourceConfig {
  std::string endpoint;  // "tcp://host:port" or "ipc:///path"
  SocketKind kind = SocketKind::kPull;
  Attach attach = Attach::kDefault;
  std::string subscribe;                 // SUB: topic prefix matched against the first frame
  std::int64_t maxMessageBytes = 65542;  // ZMQ_MAXMSGSIZE (largest ICD packet); -1 = no limit
  // ZMQ_RCVHWM, messages held per connected sender (0: no limit); a sender beyond it waits (PUSH)
  // or, for a SUB input, its publisher drops. 1000 (ZeroMQ's own default) x maxMessageBytes =
  // 62.5 MiB per sender at most (docs/operations.md, "Memory"). Not lower: libzmq 4.3 drops what
  // an ipc:// sender still had in flight when it disconnects while this pipe is full (libzmq issue
  // 4660; with 64, `staff replay --speed max` then exit lost 170-410 of 6064 packets here).
  int receiveHighWaterMark = 1000;
  CurveServerConfig curve;  // enabled: CURVE server + ZAP allow-list (bound sockets only)

  bool binds() const {
    return attach == Attach::kBind || (attach == Attach::kDefault && kind == SocketKind::kPull);
  }
  // Throws core::ConfigError naming `field` (e.g. "inputs[0]") and the fix.
  void validate(const std::string& field = "input") const;
  static ZmqSourceConfig fromProto(const v1::InputConfig& proto, const std::string& field);
};

}  // namespace staff::transport
