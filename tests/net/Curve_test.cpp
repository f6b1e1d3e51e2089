// Tests of ZeroMQ CURVE on staffd's server sockets (transport/CurveKeys, ZapHandler, Publisher and
// ZmqPacketSource with curve enabled; docs/security.md): allowed clients get everything, a client
// with another key or without CURVE gets nothing and its packets are not accepted; secret key files
// that group or others can read are refused.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <zmq.h>

#include <atomic>
#include <fstream>
#include <mutex>
#include <thread>

#include "core/Error.hpp"
#include "net/CurveKeys.hpp"
#include "net/Publisher.hpp"
#include "net/ZapHandler.hpp"
#include "net/ZmqPacketSource.hpp"
#include "staff/v1/config.pb.h"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;

struct KeyFiles {
  CurveKeyPairText pair = generateCurveKeyPair();
  std::string secretPath, publicPath;
};

KeyFiles writeKeys(const test::TempDir& dir, const std::string& name, mode_t secretMode = 0600) {
  KeyFiles k;
  k.secretPath = dir.file(name + ".secret");
  k.publicPath = dir.file(name + ".pub");
  std::ofstream(k.secretPath) << "# secret\n" << k.pair.secretKey << "\n";
  std::ofstream(k.publicPath) << k.pair.publicKey << "\n";
  ::chmod(k.secretPath.c_str(), secretMode);
  return k;
}

// How a test client authenticates: not at all, or with a CURVE key pair and the server's key.
struct ClientKeys {
  std::string publicKey, secretKey, serverKey;  // Z85; empty publicKey: no CURVE
};

void applyClient(void* s, const ClientKeys& k) {
  if (k.publicKey.empty()) return;
  ASSERT_EQ(zmq_setsockopt(s, ZMQ_CURVE_SERVERKEY, k.serverKey.c_str(), 41), 0);
  ASSERT_EQ(zmq_setsockopt(s, ZMQ_CURVE_PUBLICKEY, k.publicKey.c_str(), 41), 0);
  ASSERT_EQ(zmq_setsockopt(s, ZMQ_CURVE_SECRETKEY, k.secretKey.c_str(), 41), 0);
}

// A SUB client counting what it receives, in its own thread.
class CountingSub {
 public:
  CountingSub(const std::string& endpoint, const ClientKeys& keys)
      : ctx_(zmq_ctx_new()), sock_(zmq_socket(ctx_, ZMQ_SUB)) {
    applyClient(sock_, keys);
    zmq_setsockopt(sock_, ZMQ_SUBSCRIBE, "", 0);
    zmq_connect(sock_, endpoint.c_str());
    thread_ = std::thread([this] {
      while (running_) {
        zmq_pollitem_t it{sock_, 0, ZMQ_POLLIN, 0};
        if (zmq_poll(&it, 1, 20) <= 0) continue;
        zmq_msg_t m;
        zmq_msg_init(&m);
        while (zmq_msg_recv(&m, sock_, ZMQ_DONTWAIT) >= 0)
          if (!zmq_msg_more(&m)) frames_.fetch_add(1);
        zmq_msg_close(&m);
      }
    });
  }
  ~CountingSub() {
    running_ = false;
    thread_.join();
    zmq_close(sock_);
    zmq_ctx_term(ctx_);
  }
  std::uint64_t messages() const { return frames_.load(); }

 private:
  void* ctx_;
  void* sock_;
  std::atomic<bool> running_{true};
  std::atomic<std::uint64_t> frames_{0};
  std::thread thread_;
};

class Push {
 public:
  Push(const std::string& endpoint, const ClientKeys& keys)
      : ctx_(zmq_ctx_new()), sock_(zmq_socket(ctx_, ZMQ_PUSH)) {
    const int linger = 0;
    zmq_setsockopt(sock_, ZMQ_LINGER, &linger, sizeof linger);
    applyClient(sock_, keys);
    zmq_connect(sock_, endpoint.c_str());
  }
  ~Push() {
    zmq_close(sock_);
    zmq_ctx_term(ctx_);
  }
  // Non-blocking: a PUSH without a completed (authenticated) connection keeps or refuses it.
  void send(const std::vector<std::uint8_t>& p) {
    zmq_send(sock_, p.data(), p.size(), ZMQ_DONTWAIT);
  }

 private:
  void* ctx_;
  void* sock_;
};

CurveServerConfig serverConfig(const KeyFiles& server, const std::string& allowList) {
  CurveServerConfig c;
  c.secretKeyFile = server.secretPath;
  c.allowedClients = allowList;
  c.load("test.curve");
  return c;
}

TEST(CurveKeys, LibzmqHasCurve) {
  EXPECT_EQ(zmq_has("curve"), 1);
}

TEST(CurveKeys, KeyPairRoundTripsAndThePublicKeyIsDerived) {
  test::TempDir dir;
  const KeyFiles k = writeKeys(dir, "server");
  std::ofstream(dir.file("allowed")) << "# clients\n\n" << k.pair.publicKey << "\n";
  const CurveServerConfig c = serverConfig(k, dir.file("allowed"));
  EXPECT_TRUE(c.enabled);
  EXPECT_EQ(z85(c.secretKey), k.pair.secretKey);
  EXPECT_EQ(z85(curvePublicKey(c.secretKey, "output.curve")), k.pair.publicKey);
  ASSERT_EQ(c.allowed.size(), 1u);
  EXPECT_EQ(z85(c.allowed[0]), k.pair.publicKey);
}

TEST(CurveKeys, GroupOrWorldAccessibleSecretKeyIsRefused) {
  test::TempDir dir;
  std::ofstream(dir.file("allowed")) << generateCurveKeyPair().publicKey << "\n";
  for (mode_t mode : {0644, 0640, 0604, 0660}) {
    const KeyFiles k = writeKeys(dir, "s" + std::to_string(mode), mode);
    try {
      serverConfig(k, dir.file("allowed"));
      ADD_FAILURE() << "mode " << std::oct << mode << " accepted";
    } catch (const core::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.field(), "test.curve.secret_key_file");
      EXPECT_NE(what.find(k.secretPath), std::string::npos) << what;
      EXPECT_NE(what.find("chmod 600"), std::string::npos) << what;
      EXPECT_NE(what.find("group or others"), std::string::npos) << what;
    }
  }
  const KeyFiles ok = writeKeys(dir, "owner-only", 0400);
  EXPECT_NO_THROW(serverConfig(ok, dir.file("allowed")));
}

TEST(CurveKeys, BadKeysNameTheFileAndLine) {
  test::TempDir dir;
  const KeyFiles k = writeKeys(dir, "server");
  std::ofstream(dir.file("allowed")) << k.pair.publicKey << "\n# next is bad\nnot-a-key\n";
  try {
    serverConfig(k, dir.file("allowed"));
    ADD_FAILURE() << "bad allow-list accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.field(), "test.curve.allowed_clients");
    EXPECT_NE(std::string(e.what()).find(dir.file("allowed") + ":3:"), std::string::npos)
        << e.what();
  }
  CurveServerConfig missing;
  missing.secretKeyFile = k.secretPath;
  EXPECT_THROW(missing.load("x"), core::ConfigError);  // no allow-list: refused, not "admit anyone"
  // An allow-list that holds no key (issue 19 item 9): nobody could connect, refused at start.
  std::ofstream(dir.file("empty")) << "# no key yet\n";
  std::filesystem::create_directory(dir.file("none"));
  for (const char* list : {"empty", "none"}) {
    try {
      serverConfig(k, dir.file(list));
      ADD_FAILURE() << list << " accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.field(), "test.curve.allowed_clients");
      EXPECT_NE(std::string(e.what()).find("holds no client key"), std::string::npos) << e.what();
    }
  }
}

TEST(CurveKeys, AllowListDirectoryReadsEveryFile) {
  test::TempDir dir;
  std::filesystem::create_directory(dir.file("clients"));
  const auto a = generateCurveKeyPair(), b = generateCurveKeyPair();
  std::ofstream(dir.file("clients/a.pub")) << "# a\n" << a.publicKey << "\n";
  std::ofstream(dir.file("clients/b.pub")) << b.publicKey << "\n" << a.publicKey << "\n";
  const auto keys = readAllowList(dir.file("clients"));
  ASSERT_EQ(keys.size(), 2u);  // duplicates removed
  CurveKey ka, kb;
  ASSERT_TRUE(parseZ85Key(a.publicKey, ka));
  ASSERT_TRUE(parseZ85Key(b.publicKey, kb));
  EXPECT_TRUE(std::find(keys.begin(), keys.end(), ka) != keys.end());
  EXPECT_TRUE(std::find(keys.begin(), keys.end(), kb) != keys.end());
}

TEST(CurveKeys, OutputConfigFromProtoLoadsTheKeys) {
  test::TempDir dir;
  const KeyFiles k = writeKeys(dir, "server", 0644);
  std::ofstream(dir.file("allowed")) << generateCurveKeyPair().publicKey << "\n";
  v1::OutputConfig o;
  o.mutable_curve()->set_secret_key_file(k.secretPath);
  o.mutable_curve()->set_allowed_clients(dir.file("allowed"));
  EXPECT_THROW(PublisherConfig::fromProto(o), core::ConfigError);
  ::chmod(k.secretPath.c_str(), 0600);
  EXPECT_TRUE(PublisherConfig::fromProto(o).curve.enabled);
  v1::InputConfig in;
  in.set_endpoint("tcp://127.0.0.1:5555");
  in.set_kind(v1::InputConfig::SUB);  // connects: CURVE server role impossible
  *in.mutable_curve() = o.curve();
  EXPECT_THROW(ZmqSourceConfig::fromProto(in, "inputs[0]"), core::ConfigError);
}

TEST(CurvePublisher, OnlyAllowedSubscribersReceiveAndTheyReceiveEverything) {
  test::TempDir dir;
  const KeyFiles server = writeKeys(dir, "server");
  const KeyFiles allowed = writeKeys(dir, "allowed");
  const KeyFiles other = writeKeys(dir, "other");
  PublisherConfig pc;
  pc.endpoint = "tcp://127.0.0.1:*";
  pc.curve = serverConfig(server, allowed.publicPath);
  Publisher pub(pc);
  CountingSub good(pub.endpoint(),
                   {allowed.pair.publicKey, allowed.pair.secretKey, server.pair.publicKey});
  CountingSub wrongKey(pub.endpoint(),
                       {other.pair.publicKey, other.pair.secretKey, server.pair.publicKey});
  CountingSub plain(pub.endpoint(), {});
  // The allowed subscription arrives and the ZAP handler has refused the other key.
  ASSERT_TRUE(test::waitFor(
      [&] { return pub.stats().subscriptions >= 1 && pub.stats().authDenied >= 1; }, 10s))
      << pub.stats().subscriptions << " " << pub.stats().authDenied;
  constexpr int kMessages = 500;
  for (int i = 0; i < kMessages; ++i)
    ASSERT_TRUE(pub.publish("staff.sc1.wf.sr2", "payload " + std::to_string(i)));
  ASSERT_TRUE(test::waitFor([&] { return good.messages() == kMessages; }, 10s)) << good.messages();
  pub.close();
  EXPECT_EQ(good.messages(), static_cast<std::uint64_t>(kMessages));
  EXPECT_EQ(wrongKey.messages(), 0u);
  EXPECT_EQ(plain.messages(), 0u);
  EXPECT_EQ(pub.stats().subscriptions, 1u);  // only the allowed client ever subscribed
}

TEST(CurveSource, PacketsOfUnauthorisedPushersAreNotAccepted) {
  test::TempDir dir;
  const KeyFiles server = writeKeys(dir, "server");
  const KeyFiles allowed = writeKeys(dir, "allowed");
  const KeyFiles other = writeKeys(dir, "other");
  ZmqSourceConfig sc;
  sc.endpoint = "tcp://127.0.0.1:*";
  sc.curve = serverConfig(server, allowed.publicPath);
  ZmqPacketSource source(sc);
  Push wrongKey(source.endpoint(),
                {other.pair.publicKey, other.pair.secretKey, server.pair.publicKey});
  Push plain(source.endpoint(), {});
  Push good(source.endpoint(),
            {allowed.pair.publicKey, allowed.pair.secretKey, server.pair.publicKey});
  std::vector<std::uint8_t> packet;
  // The refused handshakes happen while next() polls (the monitor counts them).
  ASSERT_TRUE(test::waitFor(
      [&] {
        (void)source.next(packet, 10);
        return source.stats().authDenied >= 1 && source.stats().handshakeFailures >= 2;
      },
      10s))
      << source.stats().authDenied << " " << source.stats().handshakeFailures;
  for (std::uint8_t i = 0; i < 50; ++i) {
    wrongKey.send({0xBB, i});
    plain.send({0xCC, i});
  }
  ASSERT_TRUE(test::waitFor([&] { return source.stats().connections >= 1; }, 10s));
  for (std::uint8_t i = 0; i < 50; ++i) good.send({0xAA, i});
  int fromGood = 0, fromOthers = 0;
  ASSERT_TRUE(test::waitFor(
      [&] {
        while (source.next(packet, 10)) (packet[0] == 0xAA ? fromGood : fromOthers)++;
        return fromGood == 50;
      },
      10s))
      << fromGood;
  while (source.next(packet, 100)) (packet[0] == 0xAA ? fromGood : fromOthers)++;
  EXPECT_EQ(fromGood, 50);
  EXPECT_EQ(fromOthers, 0);
  EXPECT_EQ(source.stats().packets, 50u);
}

}  // namespace
}  // namespace staff::transport
