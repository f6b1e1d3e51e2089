// A ZeroMQ authentication (ZAP, RFC 27) handler for one context: admits CURVE clients whose public
// key is on an allow-list, refuses every other mechanism and key (docs/security.md).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "net/CurveKeys.hpp"
#include "ops/EventFd.hpp"

namespace staff::transport {

struct ZapStats {
  std::uint64_t requests = 0;  // ZAP requests answered
  std::uint64_t accepted = 0;  // CURVE with an allowed key: 200
  std::uint64_t denied = 0;    // anything else: 400
};

// Stores a REP socket bound to inproc://zeromq.zap.01 in the given context, the allow-list
// (sorted), a stop EventFd and the thread serving the socket. libzmq sends a ZAP request for every
// handshake on a socket of that context that has a security mechanism (CURVE server here) or a ZAP
// domain, and admits the peer only on status 200. Answers: 200 for mechanism "CURVE" with a client
// key on the list, 400 otherwise (NULL and PLAIN included, so a ZAP domain set on a NULL socket
// would refuse everyone). Must be created before the socket binds and destroyed before the context
// is terminated. Thread-safety: stats() from any thread.
class ZapHandler {
 public:
  // onRefused (may be empty) is called on the handler's thread for each refusal.
  ZapHandler(void* zmqContext, std::vector<CurveKey> allowed, std::string name,
             std::function<void()> onRefused = {});  // binds; throws
  ~ZapHandler();
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;

  ZapStats stats() const;

 private:
  void run();
  bool allowed(const void* key, std::size_t size) const;

  void* socket_ = nullptr;           // REP at inproc://zeromq.zap.01 (the thread's once started)
  std::vector<CurveKey> allowed_;    // sorted client public keys
  std::string name_;                 // socket named in log lines ("output", "inputs[0]")
  std::function<void()> onRefused_;  // e.g. the Prometheus counter
  EventFd stop_;                     // raised by the destructor
  std::chrono::steady_clock::time_point lastLog_;  // last refusal logged (thread only)
  std::atomic<std::uint64_t> requests_{0}, accepted_{0}, denied_{0};
  std::thread thread_;
};

// Makes `socket` (not yet bound) a CURVE server with the key of `curve` and ZAP domain "staff";
// throws std::runtime_error. The context needs a ZapHandler first.
void applyCurveServer(void* socket, const CurveServerConfig& curve);

}  // namespace staff::transport
