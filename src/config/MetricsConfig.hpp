// The metrics endpoint's settings (staffd.metrics), read without prometheus-cpp (ops/Metrics.hpp).
#pragma once

#include <cstdint>
#include <string>

namespace staff::v1 {
class MetricsConfig;
}

namespace staff::transport {

enum class HttpEndpoint : std::uint8_t { kServe, kNone };

struct MetricsConfig {
  std::string address = "127.0.0.1:9464";    // host:port; port 0 = ephemeral (see boundPort())
  HttpEndpoint http = HttpEndpoint::kServe;  // kNone: registry only (tests, metrics.disabled)
  std::string version;        // staff_build_info{version}; empty: the build's version
  std::string calibrationId;  // staff_build_info{calibration_id}

  // From the Protobuf configuration (staffd.metrics); empty address means the default.
  static MetricsConfig fromProto(const v1::MetricsConfig& proto);
};

}  // namespace staff::transport
