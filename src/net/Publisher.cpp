// XPUB publisher with a bounded queue, counted slow-subscriber drops and late-joiner re-sends.
#include "net/Publisher.hpp"

#include <google/protobuf/message_lite.h>
#include <zmq.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "config/Topics.hpp"
#include "core/Error.hpp"
#include "net/ZapHandler.hpp"
#include "ops/EventFd.hpp"
#include "ops/Metrics.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {
namespace {

struct Item {
  std::string topic;
  std::string payload;
  PublishTag tag;
};

// What a queued message costs against PublisherConfig::queueBytes: its octets and the bookkeeping.
std::size_t itemBytes(const std::string& topic, const std::string& payload) {
  return topic.size() + payload.size() + sizeof(Item);
}

using SteadyClock = std::chrono::steady_clock;

void setInt(void* socket, int option, int value) {
  if (zmq_setsockopt(socket, option, &value, sizeof value) != 0)
    throw std::runtime_error(std::string("zmq_setsockopt: ") + zmq_strerror(zmq_errno()));
}

}  // namespace

TopicCounters PublisherStats::total() const {
  TopicCounters t;
  for (const auto& [topic, c] : byTopic) {
    t.queued += c.queued;
    t.sent += c.sent;
    t.droppedQueueFull += c.droppedQueueFull;
    t.droppedSubscriberFull += c.droppedSubscriberFull;
    t.resent += c.resent;
    t.resendsCoalesced += c.resendsCoalesced;
  }
  return t;
}

struct Publisher::Impl {
  PublisherConfig config;
  Metrics* metrics = nullptr;
  void* ctx = nullptr;              // ZeroMQ context (terminated after the thread ends)
  void* socket = nullptr;           // XPUB; used only by the sender thread once it runs
  std::unique_ptr<ZapHandler> zap;  // CURVE only: closed before the context is terminated
  EventFd wake;                     // queue became non-empty, or close requested

  mutable std::mutex queueMutex;  // guards queue and closing
  std::condition_variable room;   // the sender took the queue (publishWaiting waits on it)
  std::vector<Item> queue;        // bounded by config.queueCapacity and config.queueBytes
  std::size_t queuedBytes = 0;    // itemBytes() of what is in queue
  bool closing = false;

  mutable std::mutex statsMutex;  // guards stats and failure
  PublisherStats stats;
  std::string failure;                     // why the sender thread stopped early; empty: it did not
  std::atomic<bool> injectFailure{false};  // simulateSocketError(): the next send throws

  std::atomic<SentObserver*> observer{nullptr};  // told about sent tagged messages
  std::map<std::string, std::string>
      lastValue;  // retained topic -> last payload (sender thread only)
  // Sender thread only: when each retained topic was last re-sent, and the topics whose re-send
  // waits for the end of its interval (a subscription came within it).
  std::map<std::string, SteadyClock::time_point> lastResend;
  std::map<std::string, bool> resendPending;
  std::thread thread;

  bool retained(const std::string& topic) const {
    for (const auto& t : config.retainedTopics)
      if (t == topic) return true;
    return false;
  }

  void countDrop(const std::string& topic, bool queueFull) {
    {
      std::lock_guard lock(statsMutex);
      auto& c = stats.byTopic[topic];
      (queueFull ? c.droppedQueueFull : c.droppedSubscriberFull)++;
    }
    if (metrics) metrics->publishDropped(topic, 1);
  }

  // Sends [topic][payload] without blocking; false when a subscriber missed it (pipe full).
  bool sendTwoFrames(const std::string& topic, const std::string& payload) {
    int rc = zmq_send(socket, topic.data(), topic.size(), ZMQ_SNDMORE | ZMQ_DONTWAIT);
    if (rc < 0 && zmq_errno() == EAGAIN) {
      // The pipe's fill level as the socket sees it moves only when it processes the readers'
      // acknowledgements, which sends do at most once a millisecond: reading ZMQ_EVENTS processes
      // them now, so a subscriber that has in fact caught up is not counted as full.
      int events = 0;
      std::size_t len = sizeof events;
      zmq_getsockopt(socket, ZMQ_EVENTS, &events, &len);
      rc = zmq_send(socket, topic.data(), topic.size(), ZMQ_SNDMORE | ZMQ_DONTWAIT);
    }
    if (rc < 0 && zmq_errno() == EAGAIN && config.subscriberWait.count() > 0) {
      // Replay: wait for the full subscriber (it reads, its acknowledgements come back) rather than
      // lose data; nothing is sent to anyone meanwhile, so no pipe is deactivated and nothing is
      // skipped silently. Bounded, so a dead subscriber cannot stop a replay for ever.
      const auto deadline = std::chrono::steady_clock::now() + config.subscriberWait;
      while (rc < 0 && zmq_errno() == EAGAIN && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        int events = 0;
        std::size_t len = sizeof events;
        zmq_getsockopt(socket, ZMQ_EVENTS, &events, &len);
        rc = zmq_send(socket, topic.data(), topic.size(), ZMQ_SNDMORE | ZMQ_DONTWAIT);
      }
      if (rc < 0 && zmq_errno() == EAGAIN) {
        std::lock_guard lock(statsMutex);
        stats.subscriberWaitTimeouts++;
      }
    }
    if (rc < 0 && zmq_errno() == EAGAIN) {
      // NODROP=0 for this one message: delivered where there is room, dropped for full pipes.
      setInt(socket, ZMQ_XPUB_NODROP, 0);
      rc = zmq_send(socket, topic.data(), topic.size(), ZMQ_SNDMORE | ZMQ_DONTWAIT);
      if (rc >= 0) rc = zmq_send(socket, payload.data(), payload.size(), ZMQ_DONTWAIT);
      setInt(socket, ZMQ_XPUB_NODROP, 1);
      if (rc < 0) throw std::runtime_error(std::string("zmq_send: ") + zmq_strerror(zmq_errno()));
      return false;
    }
    if (rc < 0) throw std::runtime_error(std::string("zmq_send: ") + zmq_strerror(zmq_errno()));
    rc = zmq_send(socket, payload.data(), payload.size(), ZMQ_DONTWAIT);
    if (rc < 0 && zmq_errno() == EAGAIN) {
      // Cannot happen while the pipes that took the first frame have room (the high-water mark
      // counts whole messages); finish the message lossily rather than leave it half sent.
      setInt(socket, ZMQ_XPUB_NODROP, 0);
      rc = zmq_send(socket, payload.data(), payload.size(), ZMQ_DONTWAIT);
      setInt(socket, ZMQ_XPUB_NODROP, 1);
      if (rc < 0) throw std::runtime_error(std::string("zmq_send: ") + zmq_strerror(zmq_errno()));
      return false;
    }
    if (rc < 0) throw std::runtime_error(std::string("zmq_send: ") + zmq_strerror(zmq_errno()));
    return true;
  }

  void send(Item& item) {
    if (injectFailure.exchange(false)) throw std::runtime_error("zmq_send: simulated socket error");
    const bool complete = sendTwoFrames(item.topic, item.payload);
    {
      std::lock_guard lock(statsMutex);
      stats.byTopic[item.topic].sent++;
    }
    if (!complete) countDrop(item.topic, false);
    if (item.tag.valid)
      if (SentObserver* o = observer.load()) o->sent(item.topic, item.tag);
    if (retained(item.topic)) {
      // Whoever subscribed since the last re-send has this newer value now: nothing is pending.
      if (auto it = resendPending.find(item.topic); it != resendPending.end() && it->second) {
        it->second = false;
        std::lock_guard lock(statsMutex);
        stats.byTopic[item.topic].resendsCoalesced++;
      }
      lastValue[item.topic] = std::move(item.payload);
    }
  }

  void resend(const std::string& topic, const std::string& payload, SteadyClock::time_point now) {
    const bool complete = sendTwoFrames(topic, payload);
    lastResend[topic] = now;
    {
      std::lock_guard lock(statsMutex);
      stats.byTopic[topic].resent++;
    }
    if (!complete) countDrop(topic, false);
  }

  // The pending re-sends whose interval is over; returns how long until the next one is due
  // (-1: none pending), for the sender's poll.
  long sendDueResends() {
    const auto now = SteadyClock::now();
    long waitMs = -1;
    for (auto& [topic, pending] : resendPending) {
      if (!pending) continue;
      const auto due = lastResend[topic] + config.retainedResendInterval;
      if (due <= now) {
        pending = false;
        resend(topic, lastValue.at(topic), now);
        continue;
      }
      const long left =
          static_cast<long>(std::chrono::ceil<std::chrono::milliseconds>(due - now).count());
      waitMs = waitMs < 0 ? left : std::min(waitMs, left);
    }
    return waitMs;
  }

  void handleSubscriptions() {
    zmq_msg_t msg;
    zmq_msg_init(&msg);
    while (zmq_msg_recv(&msg, socket, ZMQ_DONTWAIT) >= 0) {
      const auto* data = static_cast<const char*>(zmq_msg_data(&msg));
      const std::size_t size = zmq_msg_size(&msg);
      if (size == 0) continue;
      const std::string_view prefix(data + 1, size - 1);
      if (data[0] == 0) {
        std::lock_guard lock(statsMutex);
        stats.unsubscriptions++;
        continue;
      }
      {
        std::lock_guard lock(statsMutex);
        stats.subscriptions++;
      }
      const auto now = SteadyClock::now();
      for (const auto& [topic, payload] : lastValue) {
        if (!std::string_view(topic).starts_with(prefix)) continue;
        auto last = lastResend.find(topic);
        if (last == lastResend.end() || now - last->second >= config.retainedResendInterval) {
          resend(topic, payload, now);
        } else {
          bool& pending = resendPending[topic];
          if (pending) {
            std::lock_guard lock(statsMutex);
            stats.byTopic[topic].resendsCoalesced++;
          }
          pending = true;
        }
      }
    }
    zmq_msg_close(&msg);
  }

  void run() {
    std::vector<Item> batch;
    zmq_pollitem_t items[2] = {{socket, 0, ZMQ_POLLIN, 0}, {nullptr, wake.fd(), ZMQ_POLLIN, 0}};
    try {
      for (;;) {
        handleSubscriptions();
        bool stop = false;
        const long resendWaitMs = sendDueResends();
        {
          std::lock_guard lock(queueMutex);
          batch.swap(queue);
          queuedBytes = 0;
          stop = closing;
        }
        room.notify_all();
        for (auto& item : batch) send(item);
        const bool sentSome = !batch.empty();
        if (sentSome)
          if (SentObserver* o = observer.load()) o->batchDone();
        batch.clear();
        if (sentSome) continue;
        if (stop) break;
        if (zmq_poll(items, 2, resendWaitMs) < 0 && zmq_errno() != EINTR)
          throw std::runtime_error(std::string("zmq_poll: ") + zmq_strerror(zmq_errno()));
        if (items[1].revents & ZMQ_POLLIN) wake.drain();
      }
    } catch (const std::exception& e) {
      // A socket error ends the sender: failure() says why (the daemon reports it: /healthz 503);
      // what is still queued, and whatever is published later, is counted as dropped.
      std::lock_guard lock(statsMutex);
      failure = e.what();
    } catch (...) {
      std::lock_guard lock(statsMutex);
      failure = "an exception that is not a std::exception";
    }
    std::lock_guard lock(queueMutex);
    closing = true;
    for (const auto& item : queue) countDrop(item.topic, true);
    queue.clear();
    zmq_close(socket);
    socket = nullptr;
  }
};

Publisher::Publisher(const PublisherConfig& config, Metrics* metrics)
    : impl_(std::make_unique<Impl>()) {
  config.validate();
  auto& i = *impl_;
  i.config = config;
  i.metrics = metrics;
  i.queue.reserve(std::min<std::size_t>(config.queueCapacity, 1024));
  i.ctx = zmq_ctx_new();
  try {
    // The ZAP handler is bound first: without one libzmq would admit any CURVE client.
    if (config.curve.enabled)
      i.zap = std::make_unique<ZapHandler>(i.ctx, config.curve.allowed, "output", [metrics] {
        if (metrics) metrics->connectionRefused("output");
      });
  } catch (...) {
    zmq_ctx_term(i.ctx);
    throw;
  }
  i.socket = zmq_socket(i.ctx, ZMQ_XPUB);
  if (!i.socket) {
    i.zap.reset();
    zmq_ctx_term(i.ctx);
    throw std::runtime_error(std::string("zmq_socket: ") + zmq_strerror(zmq_errno()));
  }
  try {
    if (config.curve.enabled) applyCurveServer(i.socket, config.curve);
    setInt(i.socket, ZMQ_SNDHWM, config.sendHighWaterMark);
    setInt(i.socket, ZMQ_LINGER, static_cast<int>(config.linger.count()));
    setInt(i.socket, ZMQ_XPUB_VERBOSE, 1);
    setInt(i.socket, ZMQ_XPUB_NODROP, 1);
    if (config.sendBufferBytes) setInt(i.socket, ZMQ_SNDBUF, *config.sendBufferBytes);
    if (zmq_bind(i.socket, config.endpoint.c_str()) != 0)
      throw std::runtime_error("cannot bind " + config.endpoint + ": " + zmq_strerror(zmq_errno()));
    char last[1024];
    std::size_t len = sizeof last;
    if (zmq_getsockopt(i.socket, ZMQ_LAST_ENDPOINT, last, &len) == 0) endpoint_.assign(last);
  } catch (...) {
    zmq_close(i.socket);
    i.zap.reset();
    zmq_ctx_term(i.ctx);
    throw;
  }
  i.thread = std::thread([this] { impl_->run(); });
}

Publisher::~Publisher() {
  close();
}

void Publisher::close() {
  auto& i = *impl_;
  if (!i.ctx) return;
  {
    std::lock_guard lock(i.queueMutex);
    i.closing = true;
  }
  i.wake.signal();
  if (i.thread.joinable()) i.thread.join();
  i.zap.reset();
  zmq_ctx_term(i.ctx);  // waits at most the linger for output still queued in ZeroMQ
  i.ctx = nullptr;
}

void Publisher::setSentObserver(SentObserver* o) {
  impl_->observer.store(o);
}

std::string Publisher::failure() const {
  std::lock_guard lock(impl_->statsMutex);
  return impl_->failure;
}

void Publisher::simulateSocketError() {
  impl_->injectFailure.store(true);
  impl_->wake.signal();
}

bool Publisher::publish(std::string topic, std::string payload, PublishTag tag) {
  auto& i = *impl_;
  bool wasEmpty = false;
  bool accepted = false;
  {
    std::lock_guard lock(i.queueMutex);
    const std::size_t cost = itemBytes(topic, payload);
    if (!i.closing && i.queue.size() < i.config.queueCapacity &&
        (i.queue.empty() || i.queuedBytes + cost <= i.config.queueBytes)) {
      wasEmpty = i.queue.empty();
      accepted = true;
      i.queuedBytes += cost;
      {
        std::lock_guard slock(i.statsMutex);
        i.stats.byTopic[topic].queued++;
      }
      i.queue.push_back(Item{std::move(topic), std::move(payload), tag});
    }
  }
  if (!accepted) {
    i.countDrop(topic, true);
    return false;
  }
  // The sender swaps out the whole queue each time it wakes: one wake per empty -> non-empty.
  if (wasEmpty) i.wake.signal();
  return true;
}

bool Publisher::publishWaiting(std::string topic, std::string payload, PublishTag tag) {
  auto& i = *impl_;
  bool wasEmpty = false;
  {
    std::unique_lock lock(i.queueMutex);
    const std::size_t cost = itemBytes(topic, payload);
    i.room.wait(lock, [&] {
      return i.closing || i.queue.empty() ||
             (i.queue.size() < i.config.queueCapacity &&
              i.queuedBytes + cost <= i.config.queueBytes);
    });
    if (i.closing) {
      lock.unlock();
      i.countDrop(topic, true);
      return false;
    }
    wasEmpty = i.queue.empty();
    i.queuedBytes += cost;
    {
      std::lock_guard slock(i.statsMutex);
      i.stats.byTopic[topic].queued++;
    }
    i.queue.push_back(Item{std::move(topic), std::move(payload), tag});
  }
  if (wasEmpty) i.wake.signal();
  return true;
}

bool Publisher::publish(std::string topic, const google::protobuf::MessageLite& message) {
  std::string payload;
  message.SerializeToString(&payload);
  return publish(std::move(topic), std::move(payload));
}

PublisherStats Publisher::stats() const {
  PublisherStats s;
  {
    std::lock_guard lock(impl_->statsMutex);
    s = impl_->stats;
  }
  s.queueDepth = queueDepth();
  if (impl_->zap) s.authDenied = impl_->zap->stats().denied;
  return s;
}

std::map<std::string, std::uint64_t> Publisher::droppedByTopic() const {
  std::map<std::string, std::uint64_t> out;
  std::lock_guard lock(impl_->statsMutex);
  for (const auto& [topic, c] : impl_->stats.byTopic)
    if (c.dropped() > 0) out[topic] = c.dropped();
  return out;
}

std::size_t Publisher::queueBytes() const {
  std::lock_guard lock(impl_->queueMutex);
  return impl_->queuedBytes;
}

std::size_t Publisher::queueDepth() const {
  std::lock_guard lock(impl_->queueMutex);
  return impl_->queue.size();
}

}  // namespace staff::transport
