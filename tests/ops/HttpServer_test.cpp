// Tests of transport/HttpServer: routes, methods and status codes, and the per-connection limits
// that keep idle and trickling clients from holding the server (issue 19).
#include "ops/HttpServer.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "core/Error.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;

std::map<std::string, HttpHandler> routes() {
  return {{"/healthz",
           [] {
             return HttpResponse{200, "text/plain; charset=utf-8", "ok\n"};
           }},
          {"/fail", []() -> HttpResponse { throw std::runtime_error("broken"); }}};
}

int connectTo(std::uint16_t port) {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  EXPECT_EQ(::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  return s;
}

// Sends `request` and reads until the server closes (or `timeoutMs`); the raw response.
std::string exchange(std::uint16_t port, const std::string& request, int timeoutMs = 3000) {
  const int s = connectTo(port);
  ::send(s, request.data(), request.size(), MSG_NOSIGNAL);
  std::string out;
  char buf[4096];
  pollfd p{s, POLLIN, 0};
  while (::poll(&p, 1, timeoutMs) > 0) {
    const ssize_t n = ::recv(s, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(s);
  return out;
}

// True once the server has closed the connection (recv returns 0) within `timeoutMs`.
bool closedByServer(int s, int timeoutMs) {
  pollfd p{s, POLLIN, 0};
  char buf[256];
  if (::poll(&p, 1, timeoutMs) <= 0) return false;
  return ::recv(s, buf, sizeof buf, 0) <= 0;
}

TEST(HttpServer, RoutesMethodsAndStatusCodes) {
  HttpServer http("127.0.0.1:0", routes());
  ASSERT_NE(http.port(), 0);
  const auto ok = exchange(http.port(), "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(ok.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << ok;
  EXPECT_NE(ok.find("Content-Length: 3\r\n"), std::string::npos);
  EXPECT_EQ(ok.substr(ok.size() - 3), "ok\n");
  EXPECT_EQ(exchange(http.port(), "GET /healthz?x=1 HTTP/1.0\r\n\r\n").substr(0, 12),
            "HTTP/1.1 200");
  const auto head = exchange(http.port(), "HEAD /healthz HTTP/1.0\r\n\r\n");
  EXPECT_EQ(head.substr(0, 12), "HTTP/1.1 200");
  EXPECT_EQ(head.substr(head.size() - 4), "\r\n\r\n");  // no body
  EXPECT_EQ(exchange(http.port(), "POST /healthz HTTP/1.0\r\n\r\n").substr(0, 12), "HTTP/1.1 405");
  EXPECT_EQ(exchange(http.port(), "GET /nothing HTTP/1.0\r\n\r\n").substr(0, 12), "HTTP/1.1 404");
  EXPECT_EQ(exchange(http.port(), "GET /fail HTTP/1.0\r\n\r\n").substr(0, 12), "HTTP/1.1 500");
  EXPECT_EQ(exchange(http.port(), "garbage\r\n\r\n").substr(0, 12), "HTTP/1.1 400");
  EXPECT_EQ(test::httpGet(http.port(), "/healthz").status, 200);
}

TEST(HttpServer, BadAddressesAreConfigErrorsAndABusyPortARuntimeError) {
  EXPECT_THROW(HttpServer("127.0.0.1", routes()), core::ConfigError);
  EXPECT_THROW(HttpServer("127.0.0.1:70000", routes()), core::ConfigError);
  EXPECT_THROW(HttpServer("[::1:0", routes()), core::ConfigError);
  HttpServer first("127.0.0.1:0", routes());
  EXPECT_THROW(HttpServer("127.0.0.1:" + std::to_string(first.port()), routes()),
               std::runtime_error);
}

TEST(HttpServer, IdleTricklingAndOversizedRequestsAreCutWhileOthersAreServed) {
  HttpServerLimits limits;
  // The timeout is long against the probe's bound below, so that a probe made to wait for the
  // timeout (a server with a thread per connection) fails even on a loaded machine, where the
  // probe once took more than 250 ms with a 300 ms timeout (ctest -j2 at load 16).
  limits.requestTimeout = 1500ms;
  limits.maxRequestBytes = 1024;
  HttpServer http("127.0.0.1:0", routes(), limits);
  std::vector<int> idle;
  for (int i = 0; i < 50; ++i) idle.push_back(connectTo(http.port()));
  const int trickle = connectTo(http.port());
  ::send(trickle, "G", 1, MSG_NOSIGNAL);
  // While they are open, a probe is answered at once (the server has no thread per connection).
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(test::httpGet(http.port(), "/healthz", 1000).status, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1000ms);
  // Then the request timeout closes every one of them, the trickler included.
  for (int s : idle) EXPECT_TRUE(closedByServer(s, 4000));
  EXPECT_TRUE(closedByServer(trickle, 4000));
  for (int s : idle) ::close(s);
  ::close(trickle);
  EXPECT_GE(http.connectionsCut(), 51u);
  const auto big =
      exchange(http.port(), "GET /healthz HTTP/1.1\r\nX: " + std::string(2000, 'a') + "\r\n\r\n");
  EXPECT_EQ(big.substr(0, 12), "HTTP/1.1 431");
}

TEST(HttpServer, AtTheConnectionCapTheOldestGoesAndANewClientIsServed) {
  HttpServerLimits limits;
  limits.maxConnections = 8;
  limits.requestTimeout = 10s;
  HttpServer http("127.0.0.1:0", routes(), limits);
  std::vector<int> idle;
  for (int i = 0; i < 8; ++i) idle.push_back(connectTo(http.port()));
  EXPECT_EQ(test::httpGet(http.port(), "/healthz", 1000).status, 200);
  EXPECT_TRUE(closedByServer(idle.front(), 1000));  // the oldest made room
  EXPECT_FALSE(closedByServer(idle.back(), 100));
  for (int s : idle) ::close(s);
}

}  // namespace
}  // namespace staff::transport
