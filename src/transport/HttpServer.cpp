// civetweb-backed HTTP server for the metrics and probe endpoints.
#include "transport/HttpServer.hpp"

#include <civetweb.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "core/Error.hpp"

namespace staff::transport {
namespace {

thread_local std::string tLastCivetwebError;  // last message civetweb logged on this thread

int logMessage(const mg_connection*, const char* message) {
  tLastCivetwebError = message ? message : "";
  return 1;  // handled: civetweb prints nothing itself
}

void checkAddress(const std::string& address) {
  const auto colon = address.rfind(':');
  const std::string fix = "write host:port, e.g. \"127.0.0.1:9464\" or \"[::1]:9464\" (port 0: any free port)";
  if (colon == std::string::npos || colon == 0 || colon + 1 == address.size())
    throw core::ConfigError("metrics.address", "'" + address + "' is not host:port", fix);
  const std::string port = address.substr(colon + 1);
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stol(port) > 65535)
    throw core::ConfigError("metrics.address", "port '" + port + "' is not 0..65535", fix);
}

// A TCP connection attempt to the listener at `address` (host:port as configured, the bound port
// substituted), closed at once: it ends the listener thread's poll.
void pokeListener(const std::string& host, std::uint16_t port) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* res = nullptr;
  if (::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res) != 0) return;
  for (addrinfo* a = res; a; a = a->ai_next) {
    const int s = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, a->ai_protocol);
    if (s < 0) continue;
    (void)::connect(s, a->ai_addr, a->ai_addrlen);
    ::close(s);
  }
  ::freeaddrinfo(res);
}

}  // namespace

HttpServer::HttpServer(const std::string& address, std::map<std::string, HttpHandler> routes)
    : routes_(std::move(routes)) {
  checkAddress(address);
  static std::once_flag initOnce;
  std::call_once(initOnce, [] { mg_init_library(0); });

  const char* options[] = {"listening_ports", address.c_str(), "num_threads", "2",
                           "request_timeout_ms", "10000", "enable_keep_alive", "no", nullptr};
  mg_callbacks callbacks;
  std::memset(&callbacks, 0, sizeof callbacks);
  callbacks.log_message = logMessage;
  tLastCivetwebError.clear();
  ctx_ = mg_start(&callbacks, this, options);
  if (!ctx_)
    throw std::runtime_error("cannot serve HTTP on " + address + ": " +
                             (tLastCivetwebError.empty() ? "civetweb failed to start" : tLastCivetwebError));
  mg_set_request_handler(ctx_, "/", &HttpServer::dispatch, this);
  mg_server_port ports[4];
  const int n = mg_get_server_ports(ctx_, 4, ports);
  if (n >= 1) port_ = static_cast<std::uint16_t>(ports[0].port);
  // Where to reach the listener from here: a wildcard address through loopback.
  std::string host = address.substr(0, address.rfind(':'));
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  if (host.empty() || host == "0.0.0.0") host = "127.0.0.1";
  if (host == "::") host = "::1";
  wakeHost_ = host;
}

HttpServer::~HttpServer() {
  if (!ctx_) return;
  // civetweb's listener thread sees the stop flag only between polls of up to
  // SOCKET_TIMEOUT_QUANTUM (2 s in Debian's build), so mg_stop waited up to 2 s: connections to the
  // listener until mg_stop returns end each poll at once (staffd stops within 1 s of SIGTERM,
  // issue 19 item 4).
  std::atomic<bool> stopped{false};
  std::thread waker([this, &stopped] {
    while (!stopped.load()) {
      pokeListener(wakeHost_, port_);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  mg_stop(ctx_);
  stopped.store(true);
  waker.join();
}

int HttpServer::dispatch(mg_connection* conn, void* selfPtr) {
  const auto* self = static_cast<const HttpServer*>(selfPtr);
  const mg_request_info* info = mg_get_request_info(conn);
  const std::string method = info && info->request_method ? info->request_method : "";
  const std::string path = info && info->local_uri ? info->local_uri : "";
  HttpResponse response;
  if (method != "GET" && method != "HEAD") {
    response = {405, "text/plain; charset=utf-8", "method not allowed\n"};
  } else if (auto it = self->routes_.find(path); it != self->routes_.end()) {
    try {
      response = it->second();
    } catch (const std::exception& e) {
      response = {500, "text/plain; charset=utf-8", std::string(e.what()) + "\n"};
    }
  } else {
    response = {404, "text/plain; charset=utf-8", "not found\n"};
  }
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\nCache-Control: no-store\r\n"
            "Connection: close\r\n\r\n",
            response.status, mg_get_response_code_text(conn, response.status),
            response.contentType.c_str(), response.body.size());
  if (method != "HEAD") mg_write(conn, response.body.data(), response.body.size());
  return response.status;
}

}  // namespace staff::transport
