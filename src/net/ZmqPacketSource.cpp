// ZeroMQ PULL/SUB packet source with the ICD 1 last-frame rule.
#include "net/ZmqPacketSource.hpp"

#include <chrono>
#include <cstring>
#include <stdexcept>
#include <zmq.hpp>

#include "core/Error.hpp"
#include "net/ZapHandler.hpp"
#include "ops/EventFd.hpp"
#include "ops/Metrics.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {
namespace {

std::atomic<std::uint64_t> gMonitorId{0};  // makes each monitor's inproc endpoint unique

}  // namespace

struct ZmqPacketSource::Impl {
  Metrics* metrics = nullptr;  // optional: connections and disconnects
  std::string endpoint;        // staff_input_peers{input}
  zmq::context_t ctx{1};
  std::unique_ptr<ZapHandler> zap;  // CURVE only; destroyed after the sockets, before the context
  zmq::socket_t socket;
  zmq::socket_t monitor;  // PAIR receiving the socket's monitor events
  EventFd stopFd;         // raised by stop()
  zmq::message_t frame;   // receive buffer, reused
  std::atomic<std::uint64_t> messages{0}, packets{0}, multipart{0}, empty{0};
  std::atomic<std::uint64_t> connections{0}, disconnects{0}, handshakeFailures{0};
  std::atomic<bool> stopped{false};

  void drainMonitor() {
    zmq::message_t event, address;
    while (monitor.recv(event, zmq::recv_flags::dontwait)) {
      if (event.more()) (void)monitor.recv(address, zmq::recv_flags::none);
      if (event.size() < 6) continue;
      std::uint16_t id = 0;
      std::memcpy(&id, event.data(), sizeof id);
      switch (id) {
        case ZMQ_EVENT_ACCEPTED:
        case ZMQ_EVENT_CONNECTED:
          connections.fetch_add(1, std::memory_order_relaxed);
          if (metrics) metrics->inputConnected(endpoint);
          break;
        case ZMQ_EVENT_DISCONNECTED:
          disconnects.fetch_add(1, std::memory_order_relaxed);
          if (metrics) metrics->inputDisconnected(endpoint);
          break;
        case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
        case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
        case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
          handshakeFailures.fetch_add(1, std::memory_order_relaxed);
          break;
        default:
          break;
      }
    }
  }

  // Receives one whole message if one is waiting: `frame` then holds its last frame, the packet
  // (ICD 1). `keepEmpty`: an empty last frame is yielded too (the daemon counts it as a `length`
  // rejection, ICD 8); otherwise it is dropped here, counted in emptyPackets.
  bool receive(bool keepEmpty) {
    for (;;) {
      if (!socket.recv(frame, zmq::recv_flags::dontwait)) return false;
      int frames = 1;
      while (frame.more()) {  // the remaining frames of a message are delivered together
        (void)socket.recv(frame, zmq::recv_flags::none);
        ++frames;
      }
      messages.fetch_add(1, std::memory_order_relaxed);
      if (frames > 1) multipart.fetch_add(1, std::memory_order_relaxed);
      if (frame.size() == 0) {
        empty.fetch_add(1, std::memory_order_relaxed);
        if (!keepEmpty) continue;
      }
      packets.fetch_add(1, std::memory_order_relaxed);
      return true;
    }
  }

  // Waits up to timeoutMs (negative: without limit) for a message; true once `frame` holds one.
  bool wait(int timeoutMs, bool keepEmpty) {
    using Clock = std::chrono::steady_clock;
    const auto deadline = Clock::now() + std::chrono::milliseconds(timeoutMs < 0 ? 0 : timeoutMs);
    zmq_pollitem_t items[3] = {{socket.handle(), 0, ZMQ_POLLIN, 0},
                               {monitor.handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, stopFd.fd(), ZMQ_POLLIN, 0}};
    for (;;) {
      if (stopped.load(std::memory_order_relaxed)) return false;
      // Messages already queued are taken before polling (poll on a ZeroMQ socket is edge-driven).
      if (receive(keepEmpty)) return true;
      long waitMs = -1;
      if (timeoutMs >= 0) {
        // Rounded up: truncated, the last millisecond before the deadline polled with a 0 timeout
        // over and over (a busy loop of up to 1 ms at every timeout, 5 times a second when idle).
        const auto leftUs =
            std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now()).count();
        waitMs = leftUs <= 0 ? 0 : static_cast<long>((leftUs + 999) / 1000);
      }
      const int n = zmq_poll(items, 3, waitMs);
      if (n < 0 && zmq_errno() != EINTR)
        throw std::runtime_error(std::string("zmq_poll: ") + zmq_strerror(zmq_errno()));
      if (items[2].revents & ZMQ_POLLIN) {
        stopped.store(true, std::memory_order_relaxed);
        return false;
      }
      if (items[1].revents & ZMQ_POLLIN) drainMonitor();
      if ((items[0].revents & ZMQ_POLLIN) && receive(keepEmpty)) return true;
      if (timeoutMs >= 0 && Clock::now() >= deadline) {
        drainMonitor();
        return receive(keepEmpty);
      }
    }
  }
};

ZmqPacketSource::ZmqPacketSource(const ZmqSourceConfig& config, Metrics* metrics)
    : impl_(std::make_unique<Impl>()) {
  config.validate();
  impl_->metrics = metrics;
  auto& s = impl_->socket;
  s = zmq::socket_t(
      impl_->ctx, config.kind == SocketKind::kSub ? zmq::socket_type::sub : zmq::socket_type::pull);
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::maxmsgsize, config.maxMessageBytes);
  s.set(zmq::sockopt::rcvhwm, config.receiveHighWaterMark);
  if (config.kind == SocketKind::kSub) s.set(zmq::sockopt::subscribe, config.subscribe);
  if (config.curve.enabled) {
    // The ZAP handler must be bound before the socket: libzmq admits every CURVE client when there
    // is no handler in the context.
    impl_->zap = std::make_unique<ZapHandler>(impl_->ctx.handle(), config.curve.allowed,
                                              "input " + config.endpoint, [metrics] {
                                                if (metrics) metrics->connectionRefused("input");
                                              });
    applyCurveServer(s.handle(), config.curve);
  }

  const std::string monitorEndpoint =
      "inproc://staff-source-monitor-" + std::to_string(gMonitorId++);
  if (zmq_socket_monitor(s.handle(), monitorEndpoint.c_str(),
                         ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_CONNECTED | ZMQ_EVENT_DISCONNECTED |
                             ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                             ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                             ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) != 0)
    throw std::runtime_error(std::string("zmq_socket_monitor: ") + zmq_strerror(zmq_errno()));
  impl_->monitor = zmq::socket_t(impl_->ctx, zmq::socket_type::pair);
  impl_->monitor.set(zmq::sockopt::linger, 0);
  impl_->monitor.connect(monitorEndpoint);

  const bool bind = config.binds();
  try {
    if (bind)
      s.bind(config.endpoint);
    else
      s.connect(config.endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("cannot " + std::string(bind ? "bind " : "connect ") +
                             config.endpoint + ": " + e.what());
  }
  endpoint_ = s.get(zmq::sockopt::last_endpoint);
  impl_->endpoint = endpoint_;
  if (metrics) metrics->inputPeersKnown(endpoint_);
}

ZmqPacketSource::~ZmqPacketSource() {
  if (impl_) zmq_socket_monitor(impl_->socket.handle(), nullptr, 0);
}

bool ZmqPacketSource::next(std::vector<std::uint8_t>& packet, int timeoutMs) {
  if (!impl_->wait(timeoutMs, false)) return false;
  const auto* p = static_cast<const std::uint8_t*>(impl_->frame.data());
  packet.assign(p, p + impl_->frame.size());
  return true;
}

bool ZmqPacketSource::nextView(std::span<const std::uint8_t>& packet, int timeoutMs) {
  if (!impl_->wait(timeoutMs, true)) return false;
  packet = std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(impl_->frame.data()),
                                         impl_->frame.size());
  return true;
}

void ZmqPacketSource::stop() {
  impl_->stopFd.signal();
}

bool ZmqPacketSource::done() const {
  return impl_->stopped.load(std::memory_order_relaxed) || impl_->stopFd.isSignalled();
}

ZmqSourceStats ZmqPacketSource::stats() const {
  const auto& i = *impl_;
  ZmqSourceStats s;
  s.messages = i.messages.load();
  s.packets = i.packets.load();
  s.multipartMessages = i.multipart.load();
  s.emptyPackets = i.empty.load();
  s.connections = i.connections.load();
  s.disconnects = i.disconnects.load();
  s.handshakeFailures = i.handshakeFailures.load();
  if (i.zap) s.authDenied = i.zap->stats().denied;
  return s;
}

}  // namespace staff::transport
