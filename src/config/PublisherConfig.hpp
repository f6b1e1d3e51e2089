// The publisher's settings (staffd.output): endpoint, queues, late-joiner re-sends, CURVE. Read by
// the configuration without any socket (the socket itself: net/Publisher.hpp).
#pragma once

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "config/CurveServerConfig.hpp"

namespace staff::v1 {
class OutputConfig;
}

namespace staff::transport {

struct PublisherConfig {
  std::string endpoint = "tcp://127.0.0.1:5556";  // bound; "tcp://127.0.0.1:*" = ephemeral port
  // ZMQ_SNDHWM: messages queued per subscriber. ZeroMQ shares a message's octets between the
  // subscribers' pipes, so the pipes hold at most this many messages in all: 2000 x 16.5 KiB (the
  // largest message at the default output settings, an HBR spectrum) = 33 MiB (docs/operations.md).
  int sendHighWaterMark = 2000;
  std::size_t queueCapacity = 10000;   // internal queue (caller -> sender thread), messages
  std::size_t queueBytes = 16u << 20;  // the same queue, octets of topic + payload
  // A retained topic is re-sent to late joiners at most once per interval (0: at every
  // subscription).
  std::chrono::milliseconds retainedResendInterval{500};
  std::chrono::milliseconds linger{2000};   // at close: how long queued output may take
  std::vector<std::string> retainedTopics;  // re-sent to late joiners; see defaultRetained()
  std::optional<int> sendBufferBytes;       // ZMQ_SNDBUF (kernel socket buffer); unset: OS
  // Replay: a message that a subscriber's full queue refuses is retried for up to this long (the
  // subscriber slows the replay down) before it is dropped for that subscriber and counted. Zero,
  // the default and always the case live: dropped at once, the sender never waits.
  std::chrono::milliseconds subscriberWait{0};
  // The value the daemon uses in replay (output.replay_subscriber_wait_s).
  std::chrono::milliseconds replaySubscriberWait{30000};
  CurveServerConfig curve;  // enabled: only allowed CURVE clients subscribe

  // PublisherConfig with the daemon's retained topics (staff.status, staff.sc{1..4}.dc.sr2).
  static PublisherConfig defaults();
  void validate() const;  // throws core::ConfigError
  // From staffd.output (endpoint, send_high_water_mark, queue_messages, queue_bytes, linger_s,
  // replay_subscriber_wait_s, retained_resend_interval_s, curve).
  static PublisherConfig fromProto(const v1::OutputConfig& proto);
};

}  // namespace staff::transport
