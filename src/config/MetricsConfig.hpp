// The metrics endpoint's settings (staffd.metrics), read without prometheus-cpp (ops/Metrics.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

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
  // The configured spacecraft: their gauges (spin period, B_perp, last packet time, receiving)
  // exist from the start, NaN (0 for receiving) until known. Empty: spacecraft 1..4.
  std::vector<int> spacecraft;

  // From the Protobuf configuration (staffd.metrics); empty address means the default.
  static MetricsConfig fromProto(const v1::MetricsConfig& proto);
};

}  // namespace staff::transport
