// ZAP (ZeroMQ RFC 27) handler: CURVE client keys against an allow-list.
#include "net/ZapHandler.hpp"

#include <zmq.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace staff::transport {
namespace {

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";

// One frame of a multipart message; `more` says whether another follows.
struct Frame {
  std::string data;
  bool more = false;
};

bool receiveFrame(void* socket, Frame& f) {
  zmq_msg_t msg;
  zmq_msg_init(&msg);
  if (zmq_msg_recv(&msg, socket, 0) < 0) {
    zmq_msg_close(&msg);
    return false;
  }
  f.data.assign(static_cast<const char*>(zmq_msg_data(&msg)), zmq_msg_size(&msg));
  f.more = zmq_msg_more(&msg) != 0;
  zmq_msg_close(&msg);
  return true;
}

}  // namespace

void applyCurveServer(void* socket, const CurveServerConfig& curve) {
  const int one = 1;
  const char domain[] = "staff";
  if (zmq_setsockopt(socket, ZMQ_ZAP_DOMAIN, domain, sizeof domain - 1) != 0 ||
      zmq_setsockopt(socket, ZMQ_CURVE_SERVER, &one, sizeof one) != 0 ||
      zmq_setsockopt(socket, ZMQ_CURVE_SECRETKEY, curve.secretKey.data(), curve.secretKey.size()) !=
          0)
    throw std::runtime_error(std::string("cannot enable CURVE: ") + zmq_strerror(zmq_errno()));
}

ZapHandler::ZapHandler(void* zmqContext, std::vector<CurveKey> allowed, std::string name,
                       std::function<void()> onRefused)
    : allowed_(std::move(allowed)), name_(std::move(name)), onRefused_(std::move(onRefused)) {
  std::sort(allowed_.begin(), allowed_.end());
  socket_ = zmq_socket(zmqContext, ZMQ_REP);
  if (!socket_)
    throw std::runtime_error(std::string("zmq_socket (ZAP): ") + zmq_strerror(zmq_errno()));
  const int linger = 0;
  zmq_setsockopt(socket_, ZMQ_LINGER, &linger, sizeof linger);
  if (zmq_bind(socket_, kZapEndpoint) != 0) {
    const std::string err = zmq_strerror(zmq_errno());
    zmq_close(socket_);
    throw std::runtime_error(std::string("cannot bind the ZAP handler at ") + kZapEndpoint + ": " +
                             err);
  }
  thread_ = std::thread([this] { run(); });
}

ZapHandler::~ZapHandler() {
  stop_.signal();
  if (thread_.joinable()) thread_.join();
}

ZapStats ZapHandler::stats() const {
  return {requests_.load(), accepted_.load(), denied_.load()};
}

bool ZapHandler::allowed(const void* key, std::size_t size) const {
  if (size != sizeof(CurveKey)) return false;
  CurveKey k;
  std::memcpy(k.data(), key, k.size());
  return std::binary_search(allowed_.begin(), allowed_.end(), k);
}

void ZapHandler::run() {
  zmq_pollitem_t items[2] = {{socket_, 0, ZMQ_POLLIN, 0}, {nullptr, stop_.fd(), ZMQ_POLLIN, 0}};
  std::vector<Frame> request;
  for (;;) {
    if (zmq_poll(items, 2, -1) < 0) {
      if (zmq_errno() == EINTR) continue;
      break;
    }
    if (items[1].revents & ZMQ_POLLIN) break;
    if (!(items[0].revents & ZMQ_POLLIN)) continue;
    // Request (RFC 27): version, request id, domain, address, routing id, mechanism, credentials...
    request.clear();
    Frame f;
    bool ok = true;
    do {
      if (!receiveFrame(socket_, f)) {
        ok = false;
        break;
      }
      request.push_back(f);
    } while (f.more);
    if (!ok) continue;
    std::string requestId = request.size() > 1 ? request[1].data : std::string();
    bool admit = false;
    std::string text = "malformed ZAP request";
    if (request.size() >= 6 && request[0].data == "1.0") {
      const std::string& mechanism = request[5].data;
      if (mechanism != "CURVE") {
        text = "mechanism " + mechanism + " refused: CURVE required";
      } else if (request.size() >= 7 && allowed(request[6].data.data(), request[6].data.size())) {
        admit = true;
        text = "OK";
      } else {
        text = "client key not on the allow-list";
      }
      // Logged at most once every 10 s (a refused peer reconnects every 100 ms or so).
      const auto now = std::chrono::steady_clock::now();
      if (!admit && (denied_.load() == 0 || now - lastLog_ >= std::chrono::seconds(10))) {
        lastLog_ = now;
        CurveKey k{};
        std::string who;
        if (mechanism == "CURVE" && request.size() >= 7 && request[6].data.size() == k.size()) {
          std::memcpy(k.data(), request[6].data.data(), k.size());
          who = " key " + z85(k);
        }
        std::fprintf(stderr, "staffd: %s: refused a peer from %s%s: %s (%llu refused so far)\n",
                     name_.c_str(), request[3].data.c_str(), who.c_str(), text.c_str(),
                     static_cast<unsigned long long>(denied_.load() + 1));
      }
    }
    requests_.fetch_add(1);
    (admit ? accepted_ : denied_).fetch_add(1);
    if (!admit && onRefused_) onRefused_();
    // Reply: version, request id, status code, status text, user id, metadata.
    const std::string reply[6] = {
        "1.0", requestId, admit ? "200" : "400", text, admit ? "curve" : "", ""};
    for (int i = 0; i < 6; ++i)
      zmq_send(socket_, reply[i].data(), reply[i].size(), i < 5 ? ZMQ_SNDMORE : 0);
  }
  zmq_close(socket_);
  socket_ = nullptr;
}

}  // namespace staff::transport
