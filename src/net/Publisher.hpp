// The daemon's output: one ZeroMQ XPUB socket, messages of two frames [topic][payload], a bounded
// queue so that publishing never blocks, counted drops for slow subscribers, and last-value
// re-sends for late joiners (docs/topics.md).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "config/PublisherConfig.hpp"

namespace google::protobuf {
class MessageLite;
}

namespace staff::transport {

class Metrics;

// Where a message stands in the daemon's output, for the restart checkpoint (docs/journal.md).
struct PublishTag {
  bool valid = false;
  int spacecraft = 0;  // 0: not a spacecraft's deterministic output (status, rejections)
  std::uint64_t position =
      0;  // the spacecraft's deterministic messages up to and including this one
  std::uint64_t sequence = 0;  // header.sequence of the message
};

// Told, on the sender thread, about every tagged message handed to ZeroMQ: sent() per message,
// then batchDone() once per batch. Must not call back into the Publisher.
class SentObserver {
 public:
  virtual ~SentObserver() = default;
  virtual void sent(const std::string& topic, const PublishTag& tag) = 0;
  virtual void batchDone() = 0;
};

struct TopicCounters {
  std::uint64_t queued = 0;            // accepted by publish()
  std::uint64_t sent = 0;              // handed to ZeroMQ (re-sends not included)
  std::uint64_t droppedQueueFull = 0;  // publish() found the queue full (or the publisher closed)
  std::uint64_t droppedSubscriberFull = 0;  // sent, but missed by at least one full subscriber
  std::uint64_t resent = 0;                 // last-value re-sends to late joiners
  std::uint64_t resendsCoalesced = 0;  // subscriptions served by a later re-send or a new message

  std::uint64_t dropped() const { return droppedQueueFull + droppedSubscriberFull; }
};

struct PublisherStats {
  std::map<std::string, TopicCounters> byTopic;
  std::uint64_t subscriptions = 0;  // subscribe messages seen (XPUB_VERBOSE: every one)
  std::uint64_t unsubscriptions = 0;
  std::size_t queueDepth = 0;                // messages waiting for the sender thread now
  std::uint64_t authDenied = 0;              // CURVE: subscribers the ZAP handler refused
  std::uint64_t subscriberWaitTimeouts = 0;  // replay: waits for a full subscriber that ran out

  TopicCounters total() const;
};

// Stores the ZeroMQ context and XPUB socket (owned by the sender thread once started), the
// bounded queue, the last-value cache of the retained topics and the counters.
// Slow subscribers: the socket runs with ZMQ_XPUB_NODROP=1 and every send uses ZMQ_DONTWAIT. When
// a send would block (EAGAIN: a matching subscriber's pipe is at its high-water mark), that one
// message is sent with NODROP=0 instead, so it reaches every subscriber that has room and is
// dropped for the full ones, and one drop is counted for its topic (here and in
// staff_publish_dropped_total); then NODROP is 1 again. ZeroMQ's plain lossy PUB would drop
// silently. So a slow subscriber never stalls the caller or other subscribers, and what it misses
// is counted (a message missed by several subscribers counts once).
// Late joiners: ZMQ_XPUB_VERBOSE passes every subscription; on one, the cached last message of
// each retained topic it matches is sent again, byte-identical (same header.sequence), to every
// subscriber matching that topic: subscribers recognise the repeat by its sequence number. Since
// every re-send reaches every subscriber of the topic, a topic is re-sent at most once per
// retainedResendInterval: a subscription within the interval after a re-send is served by one
// re-send at its end, or by the topic's next new message if that comes first. Churning subscribers
// so cost the others at most one repeat per topic per interval (issue 19).
// Thread-safety: publish(), stats() and queueDepth() from any thread; close() and the destructor
// from one thread. Shutdown sends everything queued, then closes the socket with the configured
// linger (bounded) and joins the thread.
class Publisher {
 public:
  explicit Publisher(const PublisherConfig& config, Metrics* metrics = nullptr);  // binds; throws
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // Queues one message; never blocks. False when it was dropped because the queue is full or the
  // publisher is closed (counted under droppedQueueFull and in the metrics).
  bool publish(std::string topic, std::string payload, PublishTag tag = {});
  bool publish(std::string topic, const google::protobuf::MessageLite& message);
  // The same, but waits for room in the internal queue instead of dropping (replay back-pressure:
  // a file can be read more slowly, a live link cannot). False only once the publisher is closed.
  bool publishWaiting(std::string topic, std::string payload, PublishTag tag = {});
  // Set once, before the first tagged publish (not owned; must outlive close()).
  void setSentObserver(SentObserver* observer);
  // Flushes the queue and stops; idempotent.
  void close();
  // Why the sender thread stopped before close() (a socket error: nothing more is sent, every
  // message is counted as dropped); empty while it works. Thread-safe.
  std::string failure() const;
  // Tests (fault injection): the sender's next send fails as a socket error does.
  void simulateSocketError();

  PublisherStats stats() const;
  std::map<std::string, std::uint64_t> droppedByTopic() const;  // for the status message
  std::size_t queueDepth() const;
  std::size_t queueBytes() const;  // octets (topic + payload) waiting for the sender thread
  // The bound endpoint (ZMQ_LAST_ENDPOINT: with the port chosen for "tcp://...:*").
  const std::string& endpoint() const { return endpoint_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;  // socket, queue, cache, thread
  std::string endpoint_;        // resolved endpoint
};

}  // namespace staff::transport
