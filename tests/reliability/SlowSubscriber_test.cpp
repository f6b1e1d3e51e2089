// A slow subscriber (one message a second) on the same staffd output as a fast one: ingest and the
// fast subscriber are never held up, and the slow one's losses show in staff_publish_dropped_total
// and the status map. What is guaranteed, and what is not (libzmq counts only a lower bound,
// docs/topics.md), is in docs/reliability.md.
#include <gtest/gtest.h>

#include <csignal>
#include <set>

#include "reliability/DaemonHarness.hpp"
#include "reliability/FaultStream.hpp"

namespace staff::reliability {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;

TEST(SlowSubscriber, NeverStallsIngestOrAFastSubscriberAndItsLossesAreCounted) {
  StreamPlan plan;
  plan.segments = {{core::BitRate::kHbr, 240}};  // 240 s of HBR: ~1300 messages, most ~8 KiB
  plan.attitudes = {{0.0, 270.0, 66.0}};
  plan.slewPackets.clear();
  plan.saturatedPackets.clear();
  plan.missingPulses.clear();
  const auto stream = makeCleanStream(plan);
  std::uint64_t samples = 0;
  for (const auto& p : stream) samples += static_cast<std::uint64_t>(p.n);

  TempDir dir;
  const std::string in = dir.ipc("in"), out = dir.ipc("out");
  // A per-subscriber queue of 500 messages: the slow subscriber fills it; the fast one, which reads
  // as fast as it can, never comes near it (the input is paced, so the output has no bursts).
  const std::string cfg =
      writeConfig(dir, in, out, "send_high_water_mark: 500 queue_messages: 100000 linger_s: 5");
  ChildProcess staffd({kStaffd, "--config", cfg}, dir.file("staffd.out"), dir.file("staffd.err"));
  Subscriber fast(out);
  ASSERT_TRUE(transport::test::waitFor([&] { return fast.count("staff.status") > 0; }, 60s))
      << transport::test::readFile(dir.file("staffd.err"));
  SubscriberOptions slowOptions;
  slowOptions.receiveHighWaterMark = 1;
  slowOptions.perMessageDelay = 1000ms;
  Subscriber slow(out, slowOptions);
  ASSERT_TRUE(
      transport::test::waitFor([&] { return slow.total() > 0; }, 60s));  // connected, subscribed
  const auto metricsPort = loggedMetricsPort(transport::test::readFile(dir.file("staffd.err")));
  ASSERT_NE(metricsPort, 0) << transport::test::readFile(dir.file("staffd.err"));

  {
    void* ctx = zmq_ctx_new();
    void* push = zmq_socket(ctx, ZMQ_PUSH);
    zmq_connect(push, in.c_str());
    for (const auto& p : stream) {
      zmq_send(push, p.bytes.data(), p.bytes.size(), 0);
      if (p.type == PacketType::kScience) std::this_thread::sleep_for(25ms);  // 40x real time
    }
    const int linger = 60000;
    zmq_setsockopt(push, ZMQ_LINGER, &linger, sizeof linger);
    zmq_close(push);
    zmq_ctx_term(ctx);
  }
  // Ingest keeps going while the slow subscriber sits on its full queue: the daemon counts every
  // packet, and the fast subscriber gets every sample decoded so far.
  const std::uint64_t sent = stream.size();
  ASSERT_TRUE(transport::test::waitFor(
      [&] {
        v1::Status s;
        return s.ParseFromString(fast.last("staff.status")) && s.messages_offered() == sent &&
               s.spacecraft_size() == 1 && s.spacecraft(0).samples_published() + 4096 >= samples;
      },
      300s))
      << "ingest stalled";
  const std::size_t slowDuringRun = slow.total();
  const auto metrics = transport::test::httpGet(metricsPort, "/metrics");
  ASSERT_EQ(metrics.status, 200);
  const double droppedMetric = scrapeSum(metrics.body, "staff_publish_dropped_total");
  staffd.signal(SIGTERM);
  ASSERT_EQ(staffd.wait(300s), 0) << transport::test::readFile(dir.file("staffd.err"));
  ASSERT_TRUE(transport::test::waitFor([&] { return fast.sawFinalStatus(); }, 60s));
  const auto got = fast.take();
  const auto slowGot = slow.take();

  // The fast subscriber: every message of every topic in sequence, every sample once.
  for (const auto& [topic, payloads] : got) {
    std::uint64_t expected = 0;
    std::uint64_t gaps = 0;
    for (const auto& p : payloads) {
      const v1::Header h = headerOf(topic, p);
      if (topic.ends_with(".dc.sr2") || topic == "staff.status") {
        if (h.sequence() < expected) continue;  // a retained topic's re-send for the late joiner
      }
      gaps += h.sequence() != expected;
      expected = h.sequence() + 1;
    }
    EXPECT_EQ(gaps, 0u) << topic << ": the fast subscriber missed messages";
  }
  std::uint64_t next = 0;
  for (const auto& b : parseAll<v1::WaveformBlock>(got.at("staff.sc1.wf.sr2"))) {
    ASSERT_EQ(b.header().first_sample_index(), next);
    next += static_cast<std::uint64_t>(b.bx_nt_size());
  }
  EXPECT_EQ(next, samples);

  // The slow subscriber: far fewer messages, with sequence gaps where it missed some.
  std::size_t fastTotal = 0, slowTotal = 0;
  for (const auto& [t, v] : got) fastTotal += v.size();
  for (const auto& [t, v] : slowGot) slowTotal += v.size();
  // What the slow one missed, exactly: the messages the fast one (which missed none) has and it
  // has not, by topic and sequence number.
  std::uint64_t slowMissed = 0;
  for (const auto& [topic, payloads] : got) {
    std::set<std::uint64_t> have;
    if (slowGot.count(topic))
      for (const auto& p : slowGot.at(topic)) have.insert(headerOf(topic, p).sequence());
    std::set<std::uint64_t> all;
    for (const auto& p : payloads) all.insert(headerOf(topic, p).sequence());
    for (const auto seq : all) slowMissed += have.count(seq) ? 0 : 1;
  }
  EXPECT_LT(slowTotal, fastTotal / 2);
  EXPECT_GT(slowMissed, 0u);
  // Counted: at least one drop, in the metric and in the last status.
  v1::Status last;
  ASSERT_TRUE(last.ParseFromString(got.at("staff.status").back()));
  std::uint64_t statusDropped = 0;
  for (const auto& [topic, n] : last.publish_dropped_by_topic()) statusDropped += n;
  EXPECT_GE(droppedMetric, 1.0);
  EXPECT_GE(statusDropped, static_cast<std::uint64_t>(droppedMetric));
  // Each counted drop is a message some subscriber missed; the fast one missed none, so the count
  // is at most what the slow one missed: a lower bound, as docs/topics.md says.
  EXPECT_LE(statusDropped, slowMissed);
  std::printf(
      "slow subscriber: received %zu messages (%zu while ingest ran), fast one %zu; slow missed "
      "%llu "
      "messages; staff_publish_dropped_total %.0f during the run, %llu at the end\n",
      slowTotal, slowDuringRun, fastTotal, static_cast<unsigned long long>(slowMissed),
      droppedMetric, static_cast<unsigned long long>(statusDropped));
}

}  // namespace
}  // namespace staff::reliability
