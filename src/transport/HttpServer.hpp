// A small embedded HTTP server (civetweb) serving a fixed set of GET routes: /metrics, /healthz, ...
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>

struct mg_context;
struct mg_connection;

namespace staff::transport {

struct HttpResponse {
  int status = 200;
  std::string contentType = "text/plain; charset=utf-8";
  std::string body;
};

using HttpHandler = std::function<HttpResponse()>;

// Stores the civetweb context (its listener and worker threads) and the routes, exact paths to
// handlers. GET and HEAD only; other methods get 405, unknown paths 404. Handlers run on civetweb's
// worker threads (two), concurrently: they must be thread-safe. The routes are fixed at
// construction; destruction stops the server and joins its threads.
class HttpServer {
 public:
  // `address` is "host:port" ("127.0.0.1:9464", "[::1]:9464"); port 0 takes an ephemeral port.
  // Throws core::ConfigError for a malformed address, std::runtime_error when it cannot listen.
  HttpServer(const std::string& address, std::map<std::string, HttpHandler> routes);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // The port actually listened on (the ephemeral one when the address said 0).
  std::uint16_t port() const { return port_; }

 private:
  static int dispatch(mg_connection* conn, void* self);

  std::map<std::string, HttpHandler> routes_;  // exact request path -> handler (read-only)
  mg_context* ctx_ = nullptr;                  // the running server
  std::uint16_t port_ = 0;                     // bound port
  std::string wakeHost_;                       // the listener's address as reachable from here
};

}  // namespace staff::transport
