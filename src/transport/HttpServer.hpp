// A small embedded HTTP server serving a fixed set of GET routes: /metrics, /healthz, ...
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

namespace staff::transport {

struct HttpResponse {
  int status = 200;
  std::string contentType = "text/plain; charset=utf-8";
  std::string body;
};

using HttpHandler = std::function<HttpResponse()>;

// What one connection may cost the server (issue 19: idle and trickling connections must not take
// the probes down). Defaults: docs/operations.md, "Health, metrics and logs".
struct HttpServerLimits {
  std::size_t maxConnections = 256;                // open at once; beyond, the oldest is closed
  std::chrono::milliseconds requestTimeout{2000};  // accept to complete request head, then closed
  std::chrono::milliseconds writeTimeout{5000};    // for the response to leave, then closed
  std::size_t maxRequestBytes = 8192;              // request line and headers; beyond: 431, closed
};

// Stores the listening socket, the open connections and one thread that serves them all with
// poll(2): a connection costs a file descriptor and its buffers, never a thread, so idle or
// trickling clients cannot hold the server (civetweb, used before, gave each connection one of its
// two threads for up to its 10 s request timeout: 200 idle connections kept every probe waiting,
// docs/reliability.md "Adversarial test"). HTTP/1.0 and 1.1, GET and HEAD only (other methods 405,
// unknown paths 404), one request per connection, the response closes it. Handlers run on the
// server thread, one at a time; they must be quick and may be called while other threads run.
// The routes are fixed at construction; destruction stops the server and joins its thread.
class HttpServer {
 public:
  // `address` is "host:port" ("127.0.0.1:9464", "[::1]:9464"); port 0 takes an ephemeral port.
  // Throws core::ConfigError for a malformed address, std::runtime_error when it cannot listen.
  HttpServer(const std::string& address, std::map<std::string, HttpHandler> routes,
             const HttpServerLimits& limits = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // The port actually listened on (the ephemeral one when the address said 0).
  std::uint16_t port() const { return port_; }

  // Connections closed by the limits so far (timeouts, the connection cap, oversized requests).
  std::uint64_t connectionsCut() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;  // listener, connections, thread
  std::uint16_t port_ = 0;      // bound port
};

}  // namespace staff::transport
