// civetweb-backed HTTP server for the metrics and probe endpoints.
#include "transport/HttpServer.hpp"

#include <civetweb.h>

#include <cstring>
#include <mutex>
#include <stdexcept>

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
}

HttpServer::~HttpServer() {
  if (ctx_) mg_stop(ctx_);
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
