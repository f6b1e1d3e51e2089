// PublisherConfig: defaults, checks, the mapping from staffd.output.
#include "config/PublisherConfig.hpp"

#include <cmath>

#include "config/Topics.hpp"
#include "core/Error.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {

PublisherConfig PublisherConfig::defaults() {
  PublisherConfig c;
  c.retainedTopics = defaultRetainedTopics();
  return c;
}

void PublisherConfig::validate() const {
  if (endpoint.rfind("tcp://", 0) != 0 && endpoint.rfind("ipc://", 0) != 0 &&
      endpoint.rfind("inproc://", 0) != 0)
    throw core::ConfigError("output.endpoint",
                            "'" + endpoint + "' is not a tcp:// or ipc:// endpoint",
                            "write e.g. \"tcp://127.0.0.1:5556\" or \"ipc:///run/staff/out\"");
  if (sendHighWaterMark < 0)
    throw core::ConfigError("output.send_high_water_mark", "must be >= 0",
                            "use 2000 (the default)");
  if (queueCapacity == 0)
    throw core::ConfigError("output.queue_messages", "must be positive", "use 10000 (the default)");
  if (queueBytes < 65536)
    throw core::ConfigError("output.queue_bytes", "must be at least 65536 (one largest message)",
                            "use 16777216 (16 MiB, the default)");
  if (retainedResendInterval.count() < 0 || retainedResendInterval > std::chrono::seconds(60))
    throw core::ConfigError("output.retained_resend_interval_s", "must be 0..60 seconds",
                            "use 0.5 (the default)");
  if (linger.count() < 0)
    throw core::ConfigError("output.linger_s", "must be >= 0", "use 2 (the default)");
}

PublisherConfig PublisherConfig::fromProto(const v1::OutputConfig& proto) {
  PublisherConfig c = defaults();
  if (!proto.endpoint().empty()) c.endpoint = proto.endpoint();
  if (proto.has_send_high_water_mark()) c.sendHighWaterMark = proto.send_high_water_mark();
  if (proto.has_queue_messages()) {
    if (proto.queue_messages() <= 0)
      throw core::ConfigError("output.queue_messages", "must be positive",
                              "use 10000 (the default)");
    c.queueCapacity = static_cast<std::size_t>(proto.queue_messages());
  }
  if (proto.has_queue_bytes()) {
    if (proto.queue_bytes() < 65536 || proto.queue_bytes() > (16ull << 30))
      throw core::ConfigError("output.queue_bytes", "must be 65536..17179869184 octets",
                              "use 16777216 (16 MiB, the default)");
    c.queueBytes = static_cast<std::size_t>(proto.queue_bytes());
  }
  if (proto.has_retained_resend_interval_s()) {
    const double r = proto.retained_resend_interval_s();
    if (!(r >= 0.0) || r > 60.0)
      throw core::ConfigError("output.retained_resend_interval_s", "must be 0..60 seconds",
                              "use 0.5 (the default)");
    c.retainedResendInterval = std::chrono::milliseconds(std::llround(r * 1000.0));
  }
  if (proto.has_linger_s()) {
    if (!(proto.linger_s() >= 0.0) || !std::isfinite(proto.linger_s()))
      throw core::ConfigError("output.linger_s", "must be a non-negative number of seconds",
                              "use 2 (the default)");
    c.linger = std::chrono::milliseconds(std::llround(proto.linger_s() * 1000.0));
  }
  if (proto.has_replay_subscriber_wait_s()) {
    const double w = proto.replay_subscriber_wait_s();
    if (!(w >= 0.0) || !std::isfinite(w) || w > 86400.0)
      throw core::ConfigError("output.replay_subscriber_wait_s", "must be 0..86400 seconds",
                              "use 30 (the default)");
    c.replaySubscriberWait = std::chrono::milliseconds(std::llround(w * 1000.0));
  }
  if (proto.has_curve()) {
    c.curve.secretKeyFile = proto.curve().secret_key_file();
    c.curve.allowedClients = proto.curve().allowed_clients();
    c.curve.load("output.curve");
  }
  c.validate();
  return c;
}

}  // namespace staff::transport
