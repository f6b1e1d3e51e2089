// MetricsConfig: the mapping from staffd.metrics.
#include "config/MetricsConfig.hpp"

#include "staff/v1/config.pb.h"

namespace staff::transport {

MetricsConfig MetricsConfig::fromProto(const v1::MetricsConfig& proto) {
  MetricsConfig c;
  if (!proto.address().empty()) c.address = proto.address();
  c.http = proto.disabled() ? HttpEndpoint::kNone : HttpEndpoint::kServe;
  return c;
}

}  // namespace staff::transport
