// The control socket: REP, one reply per request.
#include "net/ControlServer.hpp"

#include <stdexcept>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "net/ZapHandler.hpp"
#include "ops/EventFd.hpp"

namespace staff::transport {

struct ControlServer::Impl {
  ControlHandler handler;
  zmq::context_t ctx{1};
  std::unique_ptr<ZapHandler> zap;  // CURVE only; destroyed after the socket, before the context
  zmq::socket_t socket;
  EventFd stopFd;
  std::atomic<std::uint64_t> requests{0}, malformed{0}, failed{0};

  ~Impl() { socket.close(); }

  static v1::ControlReply error(const std::string& what) {
    v1::ControlReply r;
    r.set_ok(false);
    r.set_error(what);
    return r;
  }

  // The reply to the frames of one request.
  v1::ControlReply answer(const std::vector<zmq::message_t>& frames) {
    if (frames.size() != 1) {
      malformed.fetch_add(1);
      return error("a request is one frame holding a staff.v1.ControlRequest, not " +
                   std::to_string(frames.size()) + " frames");
    }
    v1::ControlRequest req;
    if (!req.ParseFromArray(frames[0].data(), static_cast<int>(frames[0].size()))) {
      malformed.fetch_add(1);
      return error("the request is not a staff.v1.ControlRequest (proto/staff/v1/control.proto)");
    }
    try {
      return handler(req);
    } catch (const std::exception& e) {
      failed.fetch_add(1);
      return error(std::string("the request failed: ") + e.what());
    } catch (...) {
      failed.fetch_add(1);
      return error("the request failed");
    }
  }
};

ControlServer::ControlServer(const ControlConfig& config, ControlHandler handler,
                             std::function<void()> onRefused)
    : impl_(std::make_unique<Impl>()) {
  config.validate();
  impl_->handler = std::move(handler);
  auto& s = impl_->socket;
  s = zmq::socket_t(impl_->ctx, zmq::socket_type::rep);
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::maxmsgsize, kMaxRequestBytes);
  if (config.curve.enabled) {
    // The ZAP handler is bound before the socket: without one libzmq admits every CURVE client.
    impl_->zap = std::make_unique<ZapHandler>(impl_->ctx.handle(), config.curve.allowed, "control",
                                              std::move(onRefused));
    applyCurveServer(s.handle(), config.curve);
  }
  try {
    s.bind(config.endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("control.endpoint: cannot bind " + config.endpoint + ": " + e.what());
  }
  endpoint_ = s.get(zmq::sockopt::last_endpoint);
}

ControlServer::~ControlServer() {
  stop();
  if (thread_.joinable()) thread_.join();
}

void ControlServer::start() {
  if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
}

void ControlServer::stop() {
  impl_->stopFd.signal();
}

ControlServerStats ControlServer::stats() const {
  ControlServerStats s;
  s.requests = impl_->requests.load();
  s.malformed = impl_->malformed.load();
  s.failed = impl_->failed.load();
  if (impl_->zap) s.authDenied = impl_->zap->stats().denied;
  return s;
}

void ControlServer::run() {
  Impl& i = *impl_;
  std::vector<zmq::message_t> frames;
  std::string payload;
  for (;;) {
    zmq_pollitem_t items[2] = {{i.socket.handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, i.stopFd.fd(), ZMQ_POLLIN, 0}};
    if (zmq_poll(items, 2, -1) < 0) {
      if (zmq_errno() == EINTR) continue;
      return;  // the context is gone
    }
    if (items[1].revents & ZMQ_POLLIN) return;
    if (!(items[0].revents & ZMQ_POLLIN)) continue;
    frames.clear();
    bool more = true;
    while (more) {
      zmq::message_t m;
      if (!i.socket.recv(m, zmq::recv_flags::dontwait)) break;
      more = m.more();
      frames.push_back(std::move(m));
    }
    if (frames.empty()) continue;
    const v1::ControlReply reply = i.answer(frames);
    payload.clear();
    reply.SerializeToString(&payload);
    // REP alternates strictly: this send is what lets the socket take the next request.
    (void)i.socket.send(zmq::buffer(payload), zmq::send_flags::none);
    i.requests.fetch_add(1);
  }
}

}  // namespace staff::transport
