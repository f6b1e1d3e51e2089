// staffd's control socket (docs/operations.md, "Replay control"): a ZeroMQ REP socket answering
// ControlRequest with ControlReply (proto/staff/v1/control.proto), with CURVE when configured.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "config/ControlConfig.hpp"
#include "staff/v1/control.pb.h"

namespace staff::transport {

// Answers one well-formed request (the daemon's: replay control, or live status only). May throw:
// the server then replies with the error.
using ControlHandler = std::function<v1::ControlReply(const v1::ControlRequest&)>;

struct ControlServerStats {
  std::uint64_t requests = 0;    // replies sent
  std::uint64_t malformed = 0;   // requests that were not one ControlRequest frame (error replies)
  std::uint64_t failed = 0;      // requests the handler threw on (error replies)
  std::uint64_t authDenied = 0;  // CURVE handshakes the ZAP handler refused
};

// Stores a ZeroMQ context, its ZAP handler (CURVE only), the bound REP socket, a stop EventFd and
// the thread serving the socket. Every request gets exactly one reply, so the REP socket never
// stays waiting for a send: a request that is not one frame holding a ControlRequest gets an
// error reply saying so (not a crash, not silence), a handler that throws gets an error reply with
// what it threw. Requests are answered one at a time on the server's thread; the handler runs
// there. Requests are bounded to kMaxRequestBytes (ZMQ_MAXMSGSIZE: a larger one drops the peer).
// Thread-safety: endpoint() and stats() from any thread; stop() from any thread, once or more.
class ControlServer {
 public:
  static constexpr std::int64_t kMaxRequestBytes = 4096;

  // Binds (a ZAP handler first with CURVE); throws std::runtime_error naming control.endpoint.
  ControlServer(const ControlConfig& config, ControlHandler handler,
                std::function<void()> onRefused = {});
  ~ControlServer();  // stop(), then the socket and context are closed
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  void start();  // the serving thread
  void stop();   // ends the thread (a request being handled is answered first)
  std::string endpoint() const { return endpoint_; }  // as bound (tcp://127.0.0.1:PORT for :*)
  ControlServerStats stats() const;

 private:
  struct Impl;
  void run();
  std::unique_ptr<Impl> impl_;
  std::string endpoint_;
  std::thread thread_;
};

}  // namespace staff::transport
