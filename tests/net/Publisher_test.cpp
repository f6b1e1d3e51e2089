// Tests of transport/Publisher over real XPUB/SUB sockets (tcp and ipc on loopback): the two-frame
// format, late-joiner re-sends, bounded-queue drop accounting, and a slow subscriber that neither
// stalls a fast one nor loses messages uncounted.
#include "net/Publisher.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <optional>
#include <thread>
#include <zmq.hpp>

#include "core/Error.hpp"
#include "ops/Metrics.hpp"
#include "staff/v1/messages.pb.h"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;
using test::waitFor;

PublisherConfig tcpConfig() {
  PublisherConfig c = PublisherConfig::defaults();
  c.endpoint = "tcp://127.0.0.1:*";
  return c;
}

// Receives one whole message as its frames; empty on timeout.
std::vector<std::string> receive(zmq::socket_t& s, int timeoutMs) {
  std::vector<std::string> frames;
  zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, std::chrono::milliseconds(timeoutMs)) <= 0) return frames;
  zmq::message_t m;
  do {
    (void)s.recv(m, zmq::recv_flags::none);
    frames.emplace_back(m.to_string());
  } while (m.more());
  return frames;
}

zmq::socket_t subscriber(zmq::context_t& ctx, const std::string& endpoint,
                         const std::string& prefix, std::optional<int> rcvhwm = std::nullopt) {
  zmq::socket_t s(ctx, zmq::socket_type::sub);
  s.set(zmq::sockopt::linger, 0);
  if (rcvhwm) s.set(zmq::sockopt::rcvhwm, *rcvhwm);
  s.set(zmq::sockopt::subscribe, prefix);
  s.connect(endpoint);
  return s;
}

double metricValue(const Metrics& m, const std::string& series) {
  const std::string text = m.scrape();
  const auto at = text.find("\n" + series + " ");
  return at == std::string::npos ? -1.0 : std::stod(text.substr(at + series.size() + 2));
}

void twoFrameRoundTrip(const std::string& endpoint) {
  PublisherConfig c = PublisherConfig::defaults();
  c.endpoint = endpoint;
  Publisher pub(c);
  zmq::context_t ctx;
  auto sub = subscriber(ctx, pub.endpoint(), "staff.sc1.");
  ASSERT_TRUE(waitFor([&] { return pub.stats().subscriptions >= 1; }, 5s));

  v1::WaveformBlock block;
  block.mutable_header()->set_spacecraft(1);
  block.mutable_header()->set_sequence(0);
  block.mutable_header()->set_first_sample_index(1234);
  block.set_frame(v1::SR2);
  for (int i = 0; i < 10; ++i) block.add_bx_nt(0.5 * i);
  ASSERT_TRUE(pub.publish("staff.sc1.wf.sr2", block));
  ASSERT_TRUE(pub.publish("staff.sc2.wf.sr2", std::string("not subscribed")));
  ASSERT_TRUE(pub.publish("staff.sc1.event", std::string("second")));

  auto frames = receive(sub, 5000);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0], "staff.sc1.wf.sr2");
  v1::WaveformBlock back;
  ASSERT_TRUE(back.ParseFromString(frames[1]));
  EXPECT_EQ(back.header().first_sample_index(), 1234u);
  EXPECT_EQ(back.bx_nt_size(), 10);
  EXPECT_EQ(frames[1], block.SerializeAsString());
  frames = receive(sub, 5000);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0], "staff.sc1.event");  // staff.sc2.* was filtered out by the subscription
  EXPECT_EQ(frames[1], "second");
  pub.close();
  const auto s = pub.stats();
  EXPECT_EQ(s.total().sent, 3u);
  EXPECT_EQ(s.total().dropped(), 0u);
}

TEST(Publisher, TwoFramesTopicThenPayloadOverTcp) {
  twoFrameRoundTrip("tcp://127.0.0.1:*");
}

TEST(Publisher, TwoFramesTopicThenPayloadOverIpc) {
  test::TempDir dir;
  twoFrameRoundTrip(dir.ipc("out"));
}

TEST(Publisher, LateJoinerGetsTheRetainedLastValuesByteIdentical) {
  PublisherConfig c = tcpConfig();  // retained: staff.status, staff.sc{1..4}.dc.sr2
  Publisher pub(c);
  v1::Status status;
  status.mutable_header()->set_sequence(41);
  status.set_uptime_s(12.5);
  v1::Status newer = status;
  newer.mutable_header()->set_sequence(42);
  ASSERT_TRUE(pub.publish("staff.status", status));
  ASSERT_TRUE(pub.publish("staff.status", newer));  // the cache keeps the last one
  ASSERT_TRUE(pub.publish("staff.sc3.dc.sr2", std::string("dc3")));
  ASSERT_TRUE(pub.publish("staff.sc3.wf.sr2", std::string("not retained")));
  ASSERT_TRUE(waitFor([&] { return pub.stats().total().sent == 4; }, 5s));

  zmq::context_t ctx;
  auto first = subscriber(ctx, pub.endpoint(), "staff.status");
  auto frames = receive(first, 5000);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0], "staff.status");
  EXPECT_EQ(frames[1], newer.SerializeAsString());
  EXPECT_TRUE(receive(first, 200).empty());  // nothing else matched

  // A second joiner subscribing to everything gets both retained topics, not the waveform. The
  // re-send goes to every matching subscriber: the first one sees the same sequence again.
  auto second = subscriber(ctx, pub.endpoint(), "");
  std::map<std::string, std::string> got;
  for (int i = 0; i < 2; ++i) {
    frames = receive(second, 5000);
    ASSERT_EQ(frames.size(), 2u);
    got[frames[0]] = frames[1];
  }
  EXPECT_EQ(got["staff.status"], newer.SerializeAsString());
  EXPECT_EQ(got["staff.sc3.dc.sr2"], "dc3");
  EXPECT_TRUE(receive(second, 200).empty());
  frames = receive(first, 5000);
  ASSERT_EQ(frames.size(), 2u);
  v1::Status repeat;
  ASSERT_TRUE(repeat.ParseFromString(frames[1]));
  EXPECT_EQ(repeat.header().sequence(), 42u);
  const auto s = pub.stats();
  EXPECT_EQ(s.byTopic.at("staff.status").resent, 2u);
  EXPECT_EQ(s.byTopic.at("staff.sc3.dc.sr2").resent, 1u);
  EXPECT_EQ(s.byTopic.at("staff.sc3.wf.sr2").resent, 0u);
}

// Issue 19: many subscriptions within one re-send interval cost the existing subscriber at most two
// repeats (one at once, one at the end of the interval), and every new joiner still gets the value.
TEST(Publisher, SubscriptionChurnIsServedByAtMostOneResendPerInterval) {
  PublisherConfig c = tcpConfig();
  c.retainedResendInterval = 500ms;
  Publisher pub(c);
  v1::Status status;
  status.mutable_header()->set_sequence(7);
  ASSERT_TRUE(pub.publish("staff.status", status));
  ASSERT_TRUE(waitFor([&] { return pub.stats().total().sent == 1; }, 5s));
  zmq::context_t ctx;
  auto listener = subscriber(ctx, pub.endpoint(), "staff.status");
  ASSERT_EQ(receive(listener, 5000).size(), 2u);  // its own late-joiner copy
  std::vector<zmq::socket_t> joiners;
  for (int i = 0; i < 20; ++i) joiners.push_back(subscriber(ctx, pub.endpoint(), "staff.status"));
  for (auto& j : joiners) EXPECT_EQ(receive(j, 3000).size(), 2u);
  int repeats = 0;
  while (!receive(listener, 700).empty()) ++repeats;
  EXPECT_GE(repeats, 1);
  EXPECT_LE(repeats, 2);
  const auto s = pub.stats().byTopic.at("staff.status");
  EXPECT_LE(s.resent, 3u);  // the listener's, then at most two for the 20 joiners
  EXPECT_GE(s.resendsCoalesced, 18u);
}

// A pending re-send is not needed once the topic's next message went out: it reaches the joiners.
TEST(Publisher, ANewMessageServesTheJoinersWaitingForAResend) {
  PublisherConfig c = tcpConfig();
  c.retainedResendInterval = 2s;
  Publisher pub(c);
  v1::Status status;
  status.mutable_header()->set_sequence(1);
  ASSERT_TRUE(pub.publish("staff.status", status));
  ASSERT_TRUE(waitFor([&] { return pub.stats().total().sent == 1; }, 5s));
  zmq::context_t ctx;
  auto first = subscriber(ctx, pub.endpoint(), "staff.status");
  ASSERT_EQ(receive(first, 5000).size(), 2u);
  auto second = subscriber(ctx, pub.endpoint(), "staff.status");
  ASSERT_TRUE(waitFor(
      [&] {
        return pub.stats().byTopic.at("staff.status").resendsCoalesced == 0 &&
               pub.stats().subscriptions >= 2;
      },
      5s));
  status.mutable_header()->set_sequence(2);
  ASSERT_TRUE(pub.publish("staff.status", status));
  auto frames = receive(second, 1000);
  ASSERT_EQ(frames.size(), 2u);
  v1::Status got;
  ASSERT_TRUE(got.ParseFromString(frames[1]));
  EXPECT_EQ(got.header().sequence(), 2u);
  EXPECT_TRUE(receive(second, 2500).empty());  // no re-send of sequence 2 afterwards
  EXPECT_EQ(pub.stats().byTopic.at("staff.status").resent, 1u);
}

TEST(Publisher, FullQueueDropsAreCountedPerTopicAndNeverBlock) {
  MetricsConfig mc;
  mc.http = HttpEndpoint::kNone;
  Metrics metrics(mc);
  PublisherConfig c = tcpConfig();
  c.queueCapacity = 1;
  Publisher pub(c, &metrics);
  std::uint64_t accepted = 0, refused = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 20000; ++i)
    (pub.publish("staff.sc1.wf.sr2", std::string(16, 'x')) ? accepted : refused)++;
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  pub.close();
  EXPECT_FALSE(pub.publish("staff.sc1.wf.sr2", std::string("after close")));
  ++refused;
  const auto s = pub.stats().byTopic.at("staff.sc1.wf.sr2");
  // With room for one message the sender cannot keep up with a tight loop: some are refused.
  EXPECT_GT(refused, 1u);
  EXPECT_EQ(s.droppedQueueFull, refused);
  EXPECT_EQ(s.sent, accepted);
  EXPECT_EQ(s.queued, accepted);
  EXPECT_EQ(metricValue(metrics, "staff_publish_dropped_total{topic=\"staff.sc1.wf.sr2\"}"),
            static_cast<double>(refused));
  EXPECT_EQ(pub.droppedByTopic().at("staff.sc1.wf.sr2"), refused);
  // Loose bound (a factor far above any scheduling noise): publish() does not wait for the socket.
  EXPECT_LT(elapsed, 10s);
}

TEST(Publisher, SlowSubscriberDoesNotStallAFastOneAndWhatItMissesIsCountedAsALowerBound) {
  MetricsConfig mc;
  mc.http = HttpEndpoint::kNone;
  Metrics metrics(mc);
  PublisherConfig c = tcpConfig();
  c.sendHighWaterMark = 1000;
  c.queueCapacity = 100000;
  Publisher pub(c, &metrics);

  zmq::context_t ctx;
  zmq::context_t fastCtx;
  zmq::socket_t slow(ctx, zmq::socket_type::sub);
  slow.set(zmq::sockopt::linger, 0);
  slow.set(zmq::sockopt::rcvhwm, 1);
  slow.set(zmq::sockopt::rcvbuf, 4096);
  slow.set(zmq::sockopt::subscribe, "");
  slow.connect(pub.endpoint());
  constexpr int kMessages = 20000;
  std::atomic<int> fastReceived{0};
  std::atomic<bool> fastInOrder{true};
  std::atomic<bool> fastReady{false};
  std::thread fastThread([&] {
    // Unlimited receive queue and a context of its own: "fast" must mean fast even on a loaded
    // machine (the reader thread may be descheduled for a while; its own I/O thread keeps draining
    // the socket, never waiting behind the slow subscriber's).
    auto fast = subscriber(fastCtx, pub.endpoint(), "", 0);
    fastReady = true;
    int expected = 0;
    while (expected < kMessages) {
      auto frames = receive(fast, 5000);
      if (frames.size() != 2) break;
      if (std::stoi(frames[1].substr(0, 8)) != expected) fastInOrder = false;
      ++expected;
      fastReceived = expected;
    }
  });
  ASSERT_TRUE(waitFor([&] { return fastReady && pub.stats().subscriptions >= 2; }, 5s));

  const std::string filler(2048, 'p');
  for (int i = 0; i < kMessages; ++i) {
    char head[16];
    std::snprintf(head, sizeof head, "%08d", i);
    ASSERT_TRUE(pub.publish("staff.sc1.wf.sr2", std::string(head) + filler));
    // A steady stream, not one burst: at most ~20 MB/s, which a loaded 2-core machine's loopback
    // and one I/O thread sustain (at 50 messages per ms the fast subscriber lost messages there).
    if (i % 10 == 9) std::this_thread::sleep_for(1ms);
  }
  fastThread.join();
  EXPECT_EQ(fastReceived.load(), kMessages);  // the fast subscriber got everything, in order
  EXPECT_TRUE(fastInOrder.load());

  // Now the slow one reads what reached it. Every counted drop is a message it missed. The count
  // is a lower bound, not the exact number (docs/topics.md, "Drop accounting"): the send that
  // finds its pipe full takes that pipe out of libzmq's distribution set until the subscriber has
  // drained part of it, and the messages in between are skipped without any sign to the sender.
  // The subscriber sees every miss exactly as a header.sequence gap.
  int slowReceived = 0;
  while (receive(slow, 500).size() == 2) ++slowReceived;
  const auto s = pub.stats().byTopic.at("staff.sc1.wf.sr2");
  const auto missed = static_cast<std::uint64_t>(kMessages - slowReceived);
  std::printf("slow subscriber: received %d of %d, missed %llu, counted drops %llu\n", slowReceived,
              kMessages, static_cast<unsigned long long>(missed),
              static_cast<unsigned long long>(s.droppedSubscriberFull));
  EXPECT_LT(slowReceived, kMessages);
  EXPECT_GT(s.droppedSubscriberFull, 0u);
  EXPECT_LE(s.droppedSubscriberFull, missed);
  EXPECT_EQ(s.sent, static_cast<std::uint64_t>(kMessages));
  EXPECT_EQ(metricValue(metrics, "staff_publish_dropped_total{topic=\"staff.sc1.wf.sr2\"}"),
            static_cast<double>(s.droppedSubscriberFull));
}

TEST(Publisher, CloseFlushesWhatIsQueued) {
  PublisherConfig c = tcpConfig();
  auto pub = std::make_unique<Publisher>(c);
  zmq::context_t ctx;
  auto sub = subscriber(ctx, pub->endpoint(), "");
  ASSERT_TRUE(waitFor([&] { return pub->stats().subscriptions >= 1; }, 5s));
  for (int i = 0; i < 500; ++i) ASSERT_TRUE(pub->publish("staff.sc4.event", std::to_string(i)));
  pub.reset();  // destructor: flush, linger, join
  int n = 0;
  while (receive(sub, 500).size() == 2) ++n;
  EXPECT_EQ(n, 500);
}

TEST(Publisher, ASocketErrorIsReportedByFailureAndLaterMessagesAreCountedAsDropped) {
  Publisher pub(tcpConfig());
  EXPECT_EQ(pub.failure(), "");
  pub.simulateSocketError();
  ASSERT_TRUE(pub.publish("staff.sc1.event", "a"));  // taken by the sender, whose send fails
  ASSERT_TRUE(waitFor([&] { return !pub.failure().empty(); }, 5s));
  EXPECT_EQ(pub.failure(), "zmq_send: simulated socket error");
  EXPECT_FALSE(pub.publish("staff.sc1.event", "b"));  // the sender is gone: dropped, counted
  EXPECT_GE(pub.droppedByTopic()["staff.sc1.event"], 1u);
}

TEST(Publisher, RejectsBadConfiguration) {
  PublisherConfig c = tcpConfig();
  c.endpoint = "udp://x";
  EXPECT_THROW(Publisher p(c), core::ConfigError);
  c = tcpConfig();
  c.queueCapacity = 0;
  EXPECT_THROW(Publisher p(c), core::ConfigError);
  c = tcpConfig();
  Publisher first(c);
  c.endpoint = first.endpoint();
  EXPECT_THROW(Publisher second(c), std::runtime_error);  // address in use
}

}  // namespace
}  // namespace staff::transport

namespace staff::transport {
namespace {

// Replay mode (subscriberWait > 0): a subscriber slower than the publisher and with tiny queues
// still receives every message, in order; nothing is counted as dropped.
TEST(Publisher, ReplayWaitsForASlowSubscriberAndLosesNothing) {
  PublisherConfig c = tcpConfig();
  c.sendHighWaterMark = 20;
  c.queueCapacity = 100000;
  c.subscriberWait = std::chrono::milliseconds(20000);
  Publisher pub(c, nullptr);
  zmq::context_t ctx;
  auto slow = subscriber(ctx, pub.endpoint(), "", 5);
  ASSERT_TRUE(waitFor([&] { return pub.stats().subscriptions >= 1; }, 5s));
  constexpr int kMessages = 3000;
  const std::string filler(4000, 'x');
  std::thread producer([&] {
    for (int i = 0; i < kMessages; ++i) {
      char head[16];
      std::snprintf(head, sizeof head, "%08d", i);
      pub.publishWaiting("staff.sc1.wf.sr2", std::string(head) + filler);
    }
  });
  int expected = 0;
  bool inOrder = true;
  while (expected < kMessages) {
    auto frames = receive(slow, 10000);
    if (frames.size() != 2) break;
    if (std::stoi(frames[1].substr(0, 8)) != expected) inOrder = false;
    ++expected;
    if (expected % 100 == 0) std::this_thread::sleep_for(20ms);  // slower than the publisher
  }
  producer.join();
  EXPECT_EQ(expected, kMessages);
  EXPECT_TRUE(inOrder);
  const auto s = pub.stats();
  EXPECT_EQ(s.total().droppedSubscriberFull, 0u);
  EXPECT_EQ(s.subscriberWaitTimeouts, 0u);
}

// The wait is bounded: a subscriber that never reads costs at most subscriberWait per message, and
// what it then misses is counted.
TEST(Publisher, ReplayWaitForADeadSubscriberIsBoundedAndCounted) {
  PublisherConfig c = tcpConfig();
  c.sendHighWaterMark = 5;
  c.subscriberWait = std::chrono::milliseconds(100);
  Publisher pub(c, nullptr);
  zmq::context_t ctx;
  zmq::socket_t dead(ctx, zmq::socket_type::sub);
  dead.set(zmq::sockopt::linger, 0);
  dead.set(zmq::sockopt::rcvhwm, 1);
  dead.set(zmq::sockopt::rcvbuf, 4096);
  dead.set(zmq::sockopt::subscribe, "");
  dead.connect(pub.endpoint());
  ASSERT_TRUE(waitFor([&] { return pub.stats().subscriptions >= 1; }, 5s));
  const std::string big(64 * 1024, 'y');
  for (int i = 0; i < 200; ++i) pub.publishWaiting("staff.sc1.wf.sr2", big);
  ASSERT_TRUE(waitFor([&] { return pub.stats().total().sent == 200u; }, 60s));
  const auto s = pub.stats();
  EXPECT_GT(s.subscriberWaitTimeouts, 0u);
  EXPECT_GT(s.total().droppedSubscriberFull, 0u);
  EXPECT_LE(s.total().droppedSubscriberFull, s.subscriberWaitTimeouts);
}

}  // namespace
}  // namespace staff::transport
