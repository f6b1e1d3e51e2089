// Tests of transport/ZmqPacketSource (ICD 1: one packet per message, a single frame or the last
// frame of a multipart message) over real PULL and SUB sockets, tcp and ipc, with ZMQ_MAXMSGSIZE.
#include "net/ZmqPacketSource.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <zmq.hpp>

#include "core/Error.hpp"
#include "staff/v1/config.pb.h"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;

std::vector<std::uint8_t> bytes(std::size_t n, std::uint8_t seed) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(seed + i * 7);
  return v;
}

void sendFrames(zmq::socket_t& s, const std::vector<std::vector<std::uint8_t>>& frames) {
  for (std::size_t i = 0; i < frames.size(); ++i)
    s.send(zmq::buffer(frames[i]),
           i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
}

void lastFrameRule(const std::string& endpoint) {
  ZmqSourceConfig c;
  c.endpoint = endpoint;
  ZmqPacketSource source(c);  // PULL, bound
  zmq::context_t ctx;
  zmq::socket_t push(ctx, zmq::socket_type::push);
  push.set(zmq::sockopt::linger, 1000);
  push.connect(source.endpoint());
  const auto a = bytes(100, 1), b = bytes(300, 2), c3 = bytes(50, 3);
  sendFrames(push, {a});                             // single frame
  sendFrames(push, {bytes(5, 9), b});                // [envelope][packet]
  sendFrames(push, {bytes(5, 9), bytes(7, 8), c3});  // three frames: the last is the packet
  sendFrames(push, {bytes(5, 9), {}});               // empty last frame: dropped, counted
  std::vector<std::uint8_t> packet;
  ASSERT_TRUE(source.next(packet, 5000));
  EXPECT_EQ(packet, a);
  ASSERT_TRUE(source.next(packet, 5000));
  EXPECT_EQ(packet, b);
  ASSERT_TRUE(source.next(packet, 5000));
  EXPECT_EQ(packet, c3);
  EXPECT_FALSE(source.next(packet, 300));
  EXPECT_FALSE(source.done());  // a timeout, not the end
  const auto s = source.stats();
  EXPECT_EQ(s.messages, 4u);
  EXPECT_EQ(s.packets, 3u);
  EXPECT_EQ(s.multipartMessages, 3u);
  EXPECT_EQ(s.emptyPackets, 1u);
}

// nextView (staffd's path, issue 19) views the frame without a copy and yields an empty last frame
// too: ICD 8 makes it a `length` rejection, which the daemon counts.
TEST(ZmqPacketSource, NextViewYieldsEmptyLastFramesAsPackets) {
  ZmqSourceConfig c;
  c.endpoint = "tcp://127.0.0.1:*";
  ZmqPacketSource source(c);
  zmq::context_t ctx;
  zmq::socket_t push(ctx, zmq::socket_type::push);
  push.set(zmq::sockopt::linger, 1000);
  push.connect(source.endpoint());
  const auto a = bytes(100, 1);
  sendFrames(push, {{}});
  sendFrames(push, {a, {}});
  sendFrames(push, {bytes(5, 9), a});
  std::span<const std::uint8_t> view;
  ASSERT_TRUE(source.nextView(view, 5000));
  EXPECT_TRUE(view.empty());
  ASSERT_TRUE(source.nextView(view, 5000));
  EXPECT_TRUE(view.empty());
  ASSERT_TRUE(source.nextView(view, 5000));
  EXPECT_EQ(std::vector<std::uint8_t>(view.begin(), view.end()), a);
  EXPECT_FALSE(source.nextView(view, 200));
  const auto s = source.stats();
  EXPECT_EQ(s.messages, 3u);
  EXPECT_EQ(s.packets, 3u);
  EXPECT_EQ(s.emptyPackets, 2u);
}

TEST(ZmqPacketSource, PacketIsTheLastFrameOverTcp) {
  lastFrameRule("tcp://127.0.0.1:*");
}

TEST(ZmqPacketSource, PacketIsTheLastFrameOverIpc) {
  test::TempDir dir;
  lastFrameRule(dir.ipc("in"));
}

TEST(ZmqPacketSource, LargestIcdPacketPassesAndALargerOneIsCutOff) {
  ZmqSourceConfig c;
  c.endpoint = "tcp://127.0.0.1:*";
  ZmqPacketSource source(c);
  EXPECT_EQ(c.maxMessageBytes, 65542);
  zmq::context_t ctx;
  zmq::socket_t push(ctx, zmq::socket_type::push);
  push.set(zmq::sockopt::linger, 1000);
  push.connect(source.endpoint());
  const auto largest = bytes(65542, 4);
  sendFrames(push, {largest});
  std::vector<std::uint8_t> packet;
  ASSERT_TRUE(source.next(packet, 5000));
  EXPECT_EQ(packet, largest);

  // ZeroMQ enforces ZMQ_MAXMSGSIZE by disconnecting the sender: the frame never arrives, and the
  // only trace is the disconnect the socket monitor reports. The PUSH side reconnects by itself.
  sendFrames(push, {bytes(65543, 5)});
  EXPECT_FALSE(source.next(packet, 500));
  EXPECT_TRUE(test::waitFor(
      [&] {
        source.next(packet, 50);
        return source.stats().disconnects >= 1;
      },
      5s));
  const auto after = bytes(20, 6);
  sendFrames(push, {after});
  bool got = false;
  for (int i = 0; i < 50 && !got; ++i) got = source.next(packet, 100);
  ASSERT_TRUE(got);
  EXPECT_EQ(packet, after);
  EXPECT_EQ(source.stats().packets, 2u);
}

TEST(ZmqPacketSource, SubscriberWithPrefixConnectsToAPublisher) {
  zmq::context_t ctx;
  zmq::socket_t pub(ctx, zmq::socket_type::pub);
  pub.set(zmq::sockopt::linger, 0);
  pub.bind("tcp://127.0.0.1:*");
  ZmqSourceConfig c;
  c.endpoint = pub.get(zmq::sockopt::last_endpoint);
  c.kind = SocketKind::kSub;
  c.subscribe = "gs1";
  ZmqPacketSource source(c);
  EXPECT_FALSE(c.binds());
  const auto wanted = bytes(64, 7);
  std::vector<std::uint8_t> packet;
  // PUB drops until the subscription has arrived: repeat until the first one gets through.
  bool got = false;
  for (int i = 0; i < 100 && !got; ++i) {
    sendFrames(pub, {std::vector<std::uint8_t>{'x', 'x'}, bytes(64, 1)});
    sendFrames(pub, {std::vector<std::uint8_t>{'g', 's', '1'}, wanted});
    got = source.next(packet, 50);
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(packet, wanted);
  while (source.next(packet, 100)) EXPECT_EQ(packet, wanted);  // never the "xx" ones
}

TEST(ZmqPacketSource, StopFromAnotherThreadEndsAWaitingNext) {
  test::TempDir dir;
  ZmqSourceConfig c;
  c.endpoint = dir.ipc("stop");
  ZmqPacketSource source(c);
  std::thread stopper([&] {
    std::this_thread::sleep_for(100ms);
    source.stop();
  });
  std::vector<std::uint8_t> packet;
  EXPECT_FALSE(source.next(packet, -1));  // would wait for ever without stop()
  EXPECT_TRUE(source.done());
  EXPECT_FALSE(source.next(packet, 1000));
  stopper.join();
}

TEST(ZmqPacketSource, ConfigurationFromProtobufAndItsErrors) {
  v1::InputConfig in;
  in.set_endpoint("ipc:///tmp/x");
  in.set_kind(v1::InputConfig::SUB);
  in.set_subscribe("abc");
  auto c = ZmqSourceConfig::fromProto(in, "inputs[0]");
  EXPECT_EQ(c.kind, SocketKind::kSub);
  EXPECT_FALSE(c.binds());
  EXPECT_EQ(c.subscribe, "abc");
  EXPECT_EQ(c.maxMessageBytes, 65542);
  in.set_bind(true);
  EXPECT_TRUE(ZmqSourceConfig::fromProto(in, "inputs[0]").binds());
  in.set_connect(true);
  EXPECT_THROW(ZmqSourceConfig::fromProto(in, "inputs[0]"), core::ConfigError);
  v1::InputConfig bad;
  bad.set_endpoint("udp://1.2.3.4:5");
  try {
    ZmqSourceConfig::fromProto(bad, "inputs[1]");
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.field(), "inputs[1].endpoint");
  }
}

}  // namespace
}  // namespace staff::transport
