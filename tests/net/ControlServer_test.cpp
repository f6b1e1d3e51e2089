// Tests of transport/ControlServer: one reply per request whatever the request (garbage, several
// frames, a handler that throws), the socket answering the next one after each; CURVE through
// the ZAP handler: an allowed client is answered, another key or none is not.
#include "net/ControlServer.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <zmq.h>

#include <atomic>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "net/CurveKeys.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

// A REQ client: sends the frames, waits up to timeoutMs for the reply frame.
std::optional<std::string> request(const std::string& endpoint,
                                   const std::vector<std::string>& frames, int timeoutMs = 3000,
                                   const CurveKeyPairText* client = nullptr,
                                   const std::string& serverKey = "") {
  void* ctx = zmq_ctx_new();
  void* s = zmq_socket(ctx, ZMQ_REQ);
  int zero = 0;
  zmq_setsockopt(s, ZMQ_LINGER, &zero, sizeof zero);
  if (client) {
    zmq_setsockopt(s, ZMQ_CURVE_SERVERKEY, serverKey.c_str(), 41);
    zmq_setsockopt(s, ZMQ_CURVE_PUBLICKEY, client->publicKey.c_str(), 41);
    zmq_setsockopt(s, ZMQ_CURVE_SECRETKEY, client->secretKey.c_str(), 41);
  }
  zmq_connect(s, endpoint.c_str());
  for (std::size_t i = 0; i < frames.size(); ++i)
    zmq_send(s, frames[i].data(), frames[i].size(), i + 1 < frames.size() ? ZMQ_SNDMORE : 0);
  std::optional<std::string> reply;
  zmq_pollitem_t item{s, 0, ZMQ_POLLIN, 0};
  if (zmq_poll(&item, 1, timeoutMs) == 1) {
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, s, 0) >= 0)
      reply.emplace(static_cast<const char*>(zmq_msg_data(&m)), zmq_msg_size(&m));
    zmq_msg_close(&m);
  }
  zmq_close(s);
  zmq_ctx_term(ctx);
  return reply;
}

std::string statusRequest() {
  v1::ControlRequest r;
  r.set_verb(v1::ControlRequest::STATUS);
  return r.SerializeAsString();
}

v1::ControlReply parse(const std::optional<std::string>& bytes) {
  v1::ControlReply r;
  EXPECT_TRUE(bytes.has_value());
  if (bytes) {
    EXPECT_TRUE(r.ParseFromString(*bytes));
  }
  return r;
}

ControlConfig onLoopback() {
  ControlConfig c;
  c.endpoint = "tcp://127.0.0.1:*";
  return c;
}

TEST(ControlServer, AnswersEveryRequestOnceWhateverItHolds) {
  std::atomic<int> handled{0};
  ControlServer server(onLoopback(), [&](const v1::ControlRequest& req) {
    ++handled;
    if (req.verb() == v1::ControlRequest::SEEK) throw std::runtime_error("no file to seek in");
    v1::ControlReply r;
    r.set_ok(true);
    r.set_detail("verb " + std::to_string(req.verb()));
    return r;
  });
  server.start();
  const std::string ep = server.endpoint();
  ASSERT_EQ(ep.rfind("tcp://127.0.0.1:", 0), 0u) << ep;

  auto r = parse(request(ep, {statusRequest()}));
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.detail(), "verb 1");
  // Not a ControlRequest: an error reply, the handler not called.
  r = parse(request(ep, {std::string("\xff\xff\xff\xff garbage", 13)}));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error().find("not a staff.v1.ControlRequest"), std::string::npos) << r.error();
  // Two frames: an error reply.
  r = parse(request(ep, {statusRequest(), statusRequest()}));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error().find("2 frames"), std::string::npos) << r.error();
  // The handler throws: an error reply with what it threw.
  v1::ControlRequest seek;
  seek.set_verb(v1::ControlRequest::SEEK);
  r = parse(request(ep, {seek.SerializeAsString()}));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error().find("no file to seek in"), std::string::npos) << r.error();
  // An empty frame is a valid (empty) ControlRequest: the handler decides (verb unspecified).
  r = parse(request(ep, {std::string()}));
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.detail(), "verb 0");
  // Larger than kMaxRequestBytes: libzmq drops the peer (no reply), and the socket goes on.
  EXPECT_FALSE(request(ep, {std::string(ControlServer::kMaxRequestBytes + 1, 'x')}, 500));
  r = parse(request(ep, {statusRequest()}));
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(handled.load(), 4);
  const auto st = server.stats();
  EXPECT_EQ(st.malformed, 2u);
  EXPECT_EQ(st.failed, 1u);
  EXPECT_EQ(st.requests, 6u);
  server.stop();
}

TEST(ControlServer, ABadEndpointNamesTheField) {
  ControlConfig c;
  c.endpoint = "tcp://256.1.1.1:1";
  try {
    ControlServer s(c, [](const v1::ControlRequest&) { return v1::ControlReply(); });
    FAIL() << "bound an impossible endpoint";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("control.endpoint"), std::string::npos) << e.what();
  }
}

TEST(ControlServer, CurveAnswersAllowedClientsOnly) {
  test::TempDir dir;
  const auto server = generateCurveKeyPair();
  const auto allowed = generateCurveKeyPair();
  const auto other = generateCurveKeyPair();
  std::ofstream(dir.file("server.secret")) << server.secretKey << "\n";
  ::chmod(dir.file("server.secret").c_str(), 0600);
  std::ofstream(dir.file("allowed")) << allowed.publicKey << "\n";
  ControlConfig c = onLoopback();
  c.curve.secretKeyFile = dir.file("server.secret");
  c.curve.allowedClients = dir.file("allowed");
  c.curve.load("control.curve");
  std::atomic<int> refused{0};
  ControlServer s(
      c,
      [](const v1::ControlRequest&) {
        v1::ControlReply r;
        r.set_ok(true);
        return r;
      },
      [&] { ++refused; });
  s.start();
  EXPECT_TRUE(
      parse(request(s.endpoint(), {statusRequest()}, 3000, &allowed, server.publicKey)).ok());
  EXPECT_FALSE(request(s.endpoint(), {statusRequest()}, 500, &other, server.publicKey));
  EXPECT_FALSE(request(s.endpoint(), {statusRequest()}, 500));  // no CURVE at all
  EXPECT_TRUE(test::waitFor([&] { return s.stats().authDenied >= 1; }, std::chrono::seconds(3)));
  EXPECT_GE(refused.load(), 1);
}

}  // namespace
}  // namespace staff::transport
