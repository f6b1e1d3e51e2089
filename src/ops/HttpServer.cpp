// poll(2)-based HTTP server for the metrics and probe endpoints.
#include "ops/HttpServer.hpp"

#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <list>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <vector>

#include "core/Error.hpp"
#include "ops/EventFd.hpp"

namespace staff::transport {
namespace {

using Clock = std::chrono::steady_clock;

void checkAddress(const std::string& address) {
  const auto colon = address.rfind(':');
  const std::string fix =
      "write host:port, e.g. \"127.0.0.1:9464\" or \"[::1]:9464\" (port 0: any free port)";
  if (colon == std::string::npos || colon == 0 || colon + 1 == address.size())
    throw core::ConfigError("metrics.address", "'" + address + "' is not host:port", fix);
  const std::string port = address.substr(colon + 1);
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stol(port) > 65535)
    throw core::ConfigError("metrics.address", "port '" + port + "' is not 0..65535", fix);
  std::string host = address.substr(0, colon);
  if (host.front() == '[' && host.back() != ']')
    throw core::ConfigError("metrics.address", "'" + host + "' opens a '[' it does not close", fix);
}

const char* reasonPhrase(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 503:
      return "Service Unavailable";
    default:
      return "Unknown";
  }
}

// A listening TCP socket on host:port (numeric or a name getaddrinfo resolves), non-blocking.
int listenOn(const std::string& address) {
  const auto colon = address.rfind(':');
  std::string host = address.substr(0, colon);
  const std::string port = address.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[') host = host.substr(1, host.size() - 2);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0)
    throw std::runtime_error("cannot serve HTTP on " + address + ": " + ::gai_strerror(rc));
  std::string error = "no address";
  int fd = -1;
  for (const addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = std::strerror(errno);
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, 1024) != 0) {
      error = std::strerror(errno);
      ::close(fd);
      fd = -1;
    }
  }
  ::freeaddrinfo(found);
  if (fd < 0) throw std::runtime_error("cannot serve HTTP on " + address + ": " + error);
  return fd;
}

std::uint16_t boundPort(int fd) {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
  if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&a)->sin_port);
  if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&a)->sin6_port);
  return 0;
}

}  // namespace

struct HttpServer::Impl {
  struct Connection {
    int fd = -1;
    Clock::time_point deadline;  // request head by then; once answering, the response sent by then
    std::string in;              // request octets so far (up to maxRequestBytes)
    std::string out;             // the response, once known
    std::size_t sent = 0;        // octets of `out` written
    bool answering = false;
  };

  std::map<std::string, HttpHandler> routes;  // exact request path -> handler (read-only)
  HttpServerLimits limits;
  int listener = -1;
  EventFd stop;                       // raised by the destructor
  std::list<Connection> connections;  // oldest first (server thread only)
  std::atomic<std::uint64_t> cut{0};  // connections closed by the limits
  std::thread thread;

  void close(std::list<Connection>::iterator it, bool byLimit) {
    ::close(it->fd);
    connections.erase(it);
    if (byLimit) cut.fetch_add(1, std::memory_order_relaxed);
  }

  HttpResponse dispatch(std::string_view method, std::string_view path) const {
    if (method != "GET" && method != "HEAD")
      return {405, "text/plain; charset=utf-8", "method not allowed\n"};
    const auto it = routes.find(std::string(path));
    if (it == routes.end()) return {404, "text/plain; charset=utf-8", "not found\n"};
    try {
      return it->second();
    } catch (const std::exception& e) {
      return {500, "text/plain; charset=utf-8", std::string(e.what()) + "\n"};
    }
  }

  // The request head is complete in c.in: parse "METHOD SP TARGET SP VERSION" and answer.
  void answer(Connection& c) {
    const std::string_view head(c.in);
    const std::string_view line = head.substr(0, head.find_first_of("\r\n"));
    const auto sp1 = line.find(' ');
    const auto sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
    HttpResponse r;
    std::string_view method;
    if (sp1 == std::string_view::npos || sp2 == std::string_view::npos ||
        !line.substr(sp2 + 1).starts_with("HTTP/")) {
      r = {400, "text/plain; charset=utf-8", "bad request\n"};
    } else {
      method = line.substr(0, sp1);
      std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
      target = target.substr(0, target.find('?'));  // the query plays no part in routing
      r = dispatch(method, target);
    }
    respond(c, r, method != "HEAD");
  }

  void respond(Connection& c, const HttpResponse& r, bool withBody) {
    char head[256];
    std::snprintf(
        head, sizeof head,
        "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\nCache-Control: no-store\r\n"
        "Connection: close\r\n\r\n",
        r.status, reasonPhrase(r.status), r.contentType.c_str(), r.body.size());
    c.out = head;
    if (withBody) c.out += r.body;
    c.answering = true;
    c.deadline = Clock::now() + limits.writeTimeout;
    c.in.clear();
    c.in.shrink_to_fit();
  }

  // Reads what is there; false when the connection is done with (closed by the peer, an error).
  bool readFrom(Connection& c) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::recv(c.fd, buf, sizeof buf, 0);
      if (n == 0) return false;
      if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
      const std::size_t room = limits.maxRequestBytes - c.in.size();
      c.in.append(buf, std::min(static_cast<std::size_t>(n), room));
      const auto end = c.in.find("\r\n\r\n");
      if (end != std::string::npos || c.in.find("\n\n") != std::string::npos) {
        answer(c);
        return true;
      }
      if (c.in.size() >= limits.maxRequestBytes) {
        cut.fetch_add(1, std::memory_order_relaxed);
        respond(c, {431, "text/plain; charset=utf-8", "request head too large\n"}, true);
        return true;
      }
    }
  }

  // Writes what the socket takes; false once everything is sent (or on an error).
  bool writeTo(Connection& c) {
    while (c.sent < c.out.size()) {
      const ssize_t n = ::send(c.fd, c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL);
      if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
      c.sent += static_cast<std::size_t>(n);
    }
    ::shutdown(c.fd, SHUT_WR);
    return false;
  }

  void acceptAll() {
    for (;;) {
      const int fd = ::accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) return;  // EAGAIN, or an error of that one connection (ECONNABORTED, EMFILE...)
      // At the cap, the oldest connection goes: a new client (a probe) always gets its turn, and
      // idle ones fall out first.
      if (connections.size() >= limits.maxConnections) {
        auto victim = std::find_if(connections.begin(), connections.end(),
                                   [](const Connection& c) { return !c.answering; });
        close(victim != connections.end() ? victim : connections.begin(), true);
      }
      connections.push_back(Connection{fd, Clock::now() + limits.requestTimeout, {}, {}, 0, false});
    }
  }

  void run() {
    std::vector<pollfd> fds;
    std::vector<std::list<Connection>::iterator> byIndex;
    for (;;) {
      const auto now = Clock::now();
      for (auto it = connections.begin(); it != connections.end();) {
        const auto next = std::next(it);
        if (it->deadline <= now) close(it, true);
        it = next;
      }
      fds.assign({{stop.fd(), POLLIN, 0}, {listener, POLLIN, 0}});
      byIndex.clear();
      auto earliest = Clock::time_point::max();
      for (auto it = connections.begin(); it != connections.end(); ++it) {
        fds.push_back({it->fd, static_cast<short>(it->answering ? POLLOUT : POLLIN), 0});
        byIndex.push_back(it);
        earliest = std::min(earliest, it->deadline);
      }
      int timeoutMs = -1;
      if (earliest != Clock::time_point::max())
        timeoutMs = static_cast<int>(std::max<long>(
            0, std::chrono::ceil<std::chrono::milliseconds>(earliest - Clock::now()).count()));
      if (::poll(fds.data(), fds.size(), timeoutMs) < 0 && errno != EINTR) return;
      if (fds[0].revents & POLLIN) return;
      for (std::size_t i = 0; i < byIndex.size(); ++i) {
        const short ev = fds[i + 2].revents;
        if (ev == 0) continue;
        Connection& c = *byIndex[i];
        const bool keep =
            c.answering ? writeTo(c) : (ev & (POLLIN | POLLHUP | POLLERR)) && readFrom(c);
        if (!keep) {
          close(byIndex[i], false);
        } else if (c.answering && !(ev & POLLOUT)) {
          // Answered just now: try to send at once (the usual case: it all fits the socket buffer).
          if (!writeTo(c)) close(byIndex[i], false);
        }
      }
      if (fds[1].revents & POLLIN) acceptAll();
    }
  }
};

HttpServer::HttpServer(const std::string& address, std::map<std::string, HttpHandler> routes,
                       const HttpServerLimits& limits)
    : impl_(std::make_unique<Impl>()) {
  checkAddress(address);
  impl_->routes = std::move(routes);
  impl_->limits = limits;
  impl_->listener = listenOn(address);
  port_ = boundPort(impl_->listener);
  impl_->thread = std::thread([this] { impl_->run(); });
}

HttpServer::~HttpServer() {
  impl_->stop.signal();
  if (impl_->thread.joinable()) impl_->thread.join();
  for (auto& c : impl_->connections) ::close(c.fd);
  ::close(impl_->listener);
}

std::uint64_t HttpServer::connectionsCut() const {
  return impl_->cut.load(std::memory_order_relaxed);
}

}  // namespace staff::transport
