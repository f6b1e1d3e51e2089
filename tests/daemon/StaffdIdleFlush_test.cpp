// End of a pass (issue 16 item 1, tracker.idle_flush_s), with the real staffd process: a live
// stream pushed over ZeroMQ and then nothing, no SIGTERM. After idle_flush_s the tail that waited
// for the deconvolver's half kernel is published (published == decoded), the segment ends as at a
// gap (EDGE, SEGMENT_END), data that resumes later opens a new segment, and with the input journal
// a SIGKILL after an idle flush and a restart continue the run with every sample index once.
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <set>

#include "StaffdClients.hpp"
#include "core/QualityFlags.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "support/TestSupport.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;
using cd = std::complex<double>;

constexpr const char* kStaffd = STAFFD_BIN;

// NBR 60 s then HBR 8 s (a planned rate change), the attitude from the start.
pipeline::testing::StreamOut passStream() {
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 60.0, 0.0}, {core::BitRate::kHbr, 8.0, 0.0}};
  spec.tones = {{Eigen::Vector3cd(cd(25, 0), cd(-10, 0), cd(5, 0)), 0.0}};
  const frames::FrameChain chain{frames::FrameChainConfig{}};
  return pipeline::testing::makeStream(spec, chain);
}

// The packets up to the one that completes `samples` science samples (a cut inside the NBR part).
std::size_t cutAfterSamples(const pipeline::testing::StreamOut& s, std::uint64_t samples) {
  std::size_t cut = 0;
  for (std::uint64_t n = 0; cut < s.packets.size() && n < samples; ++cut)
    n += test::scienceSamples(s.packets[cut]);
  return cut;
}

struct Rig {
  TempDir dir;
  std::string in = dir.ipc("in"), out = dir.ipc("out");
  std::string config = dir.file("staffd.textproto");
  std::uint16_t metricsPort = transport::test::freeLoopbackPort();
  explicit Rig(const std::string& extra = "",
               const std::string& tracker = "reorder_timeout_s: 1 idle_flush_s: 2") {
    std::ofstream(config) << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
                          << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                          << "/config/transfer-functions\" }\n"
                          << "spacecraft { id: 1 }\n"
                          // Short, so that the test is: held packets go at 1 s, the segment at 2 s.
                          << "tracker { " << tracker << " }\n"
                          << "output { endpoint: \"" << out << "\" status_interval_s: 0.2 }\n"
                          << "metrics { address: \"127.0.0.1:" << metricsPort << "\" }\n"
                          << extra;
  }
  std::unique_ptr<ChildProcess> start(const std::string& name) {
    return std::make_unique<ChildProcess>(std::vector<std::string>{kStaffd, "--config", config},
                                          dir.file(name + ".out"), dir.file(name + ".err"));
  }
  std::string log(const std::string& name) {
    return transport::test::readFile(dir.file(name + ".err"));
  }
  void push(const pipeline::testing::StreamOut& s, std::size_t from, std::size_t to) {
    test::PushClient p(in);
    for (std::size_t i = from; i < to; ++i) p.send(s.packets[i]);
  }
  double metric(const std::string& name, const std::string& labels) {
    const std::string body = transport::test::httpGet(metricsPort, "/metrics").body;
    const std::string key = name + "{" + labels + "} ";
    const auto at = body.find(key);
    return at == std::string::npos ? -1.0 : std::stod(body.substr(at + key.size()));
  }
};

std::optional<v1::Status> lastStatus(test::CollectingSub& sub) {
  const auto p = sub.payloads("staff.status");
  if (p.empty()) return std::nullopt;
  v1::Status s;
  if (!s.ParseFromString(p.back())) return std::nullopt;
  return s;
}

// Everything decoded so far is published and the subscriber has all of it: `samples` in all.
// `publishedHere`: what this process published (after a restart, the re-run's first part was
// published before it and is suppressed).
bool allOut(test::CollectingSub& sub, std::uint64_t samples,
            std::optional<std::uint64_t> publishedHere = {}) {
  const auto st = lastStatus(sub);
  if (!st || st->spacecraft_size() != 1) return false;
  const auto& x = st->spacecraft(0);
  if (x.samples_decoded() != samples || x.samples_published() != publishedHere.value_or(samples))
    return false;
  std::uint64_t got = 0;
  for (const auto& p : sub.payloads("staff.sc1.wf.sr2")) {
    v1::WaveformBlock b;
    if (b.ParseFromString(p)) got += static_cast<std::uint64_t>(b.bx_nt_size());
  }
  return got >= samples;
}

// The SR2 waveform as received: every index from 0 exactly once (a repeated sequence number, a
// late-joiner re-send, is skipped), and the quality of each sample.
struct Received {
  std::vector<std::uint32_t> quality;  // by sample index
  std::set<std::string> runIds;
  std::vector<std::string> segmentStarts;
  std::map<v1::EventKind, int> events;
  bool contiguous = true;
};

Received received(test::CollectingSub& sub) {
  Received r;
  for (const auto& [topic, payloads] : sub.all()) {
    std::optional<std::uint64_t> last;
    for (const auto& p : payloads) {
      const v1::Header h = test::headerOf(topic, p);
      r.runIds.insert(h.run_id());
      if (last && h.sequence() == *last) continue;
      if (last && h.sequence() != *last + 1) r.contiguous = false;
      last = h.sequence();
      if (topic == "staff.sc1.wf.sr2") {
        v1::WaveformBlock b;
        EXPECT_TRUE(b.ParseFromString(p));
        EXPECT_EQ(b.header().first_sample_index(), r.quality.size()) << "an index twice or missing";
        for (int i = 0; i < b.bx_nt_size(); ++i) r.quality.push_back(b.quality(i));
      } else if (topic == "staff.sc1.event") {
        v1::Event e;
        EXPECT_TRUE(e.ParseFromString(p));
        r.events[e.kind()]++;
        if (e.kind() == v1::SEGMENT_START) r.segmentStarts.push_back(e.reason());
      }
    }
  }
  return r;
}

TEST(StaffdIdleFlush, TheEndOfALivePassIsPublishedWithoutSigterm) {
  const auto stream = passStream();
  const std::size_t cut = cutAfterSamples(stream, 50 * 25);  // 50 s of NBR (more than Nkern 1024)
  std::uint64_t firstPart = 0;
  for (std::size_t i = 0; i < cut; ++i) firstPart += test::scienceSamples(stream.packets[i]);
  Rig s;
  auto d = s.start("d");
  test::CollectingSub sub(s.out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 30s)) << s.log("d");

  // A first part, then silence: after idle_flush_s it is all out (the NBR half kernel, 512
  // samples, would otherwise wait for the next packet).
  s.push(stream, 0, cut);
  ASSERT_TRUE(waitFor([&] { return allOut(sub, firstPart); }, 60s)) << s.log("d");
  EXPECT_EQ(s.metric("staff_idle_flushes_total", "sc=\"1\""), 1.0);
  // The rest of the stream (counts and time follow on): a new segment, then silence again.
  s.push(stream, cut, stream.packets.size());
  ASSERT_TRUE(waitFor([&] { return allOut(sub, stream.samples); }, 60s)) << s.log("d");
  EXPECT_EQ(s.metric("staff_samples_decoded_total", "sc=\"1\""),
            static_cast<double>(stream.samples));
  EXPECT_EQ(s.metric("staff_samples_published_total", "frame=\"sr2\",sc=\"1\""),
            static_cast<double>(stream.samples));
  EXPECT_EQ(s.metric("staff_idle_flushes_total", "sc=\"1\""), 2.0);
  EXPECT_NE(s.log("d").find("idle_flush"), std::string::npos) << s.log("d");
  std::this_thread::sleep_for(300ms);
  sub.stop();

  const Received r = received(sub);
  EXPECT_TRUE(r.contiguous);
  EXPECT_EQ(r.runIds.size(), 1u);
  ASSERT_EQ(r.quality.size(), stream.samples);
  // Both ends of each segment carry EDGE: the idle flush ended them as a gap does.
  for (const std::uint64_t i : {std::uint64_t{0}, firstPart - 1, firstPart, stream.samples - 1})
    EXPECT_NE(r.quality[i] & core::kEdge, 0u) << "sample " << i;
  EXPECT_EQ(r.quality[firstPart / 2] & core::kEdge, 0u);
  EXPECT_EQ(r.segmentStarts,
            (std::vector<std::string>{"first", "after_idle_flush", "rate_change"}));
  EXPECT_EQ(r.events.at(v1::SEGMENT_END), 3);
  EXPECT_EQ(r.events.count(v1::GAP), 0u) << "nothing is missing: no GAP";
  EXPECT_EQ(r.events.at(v1::MODE_CHANGE), 1);

  d->signal(SIGTERM);
  EXPECT_EQ(d->wait(30s), 0) << s.log("d");
}

// The idle flush is journalled: a SIGKILL after it and a restart re-run the journal to the same
// segments, so the restarted run publishes every index once and ends its segment at the same place.
TEST(StaffdIdleFlush, ARestartAfterAnIdleFlushContinuesTheRunWithEveryIndexOnce) {
  const auto stream = passStream();
  const std::size_t cut = cutAfterSamples(stream, 50 * 25);
  std::uint64_t firstPart = 0;
  for (std::size_t i = 0; i < cut; ++i) firstPart += test::scienceSamples(stream.packets[i]);
  Rig s("journal { directory: \"journal\" }\n");
  auto a = s.start("a");
  test::CollectingSub sub(s.out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 30s)) << s.log("a");
  s.push(stream, 0, cut);
  ASSERT_TRUE(waitFor([&] { return allOut(sub, firstPart); }, 60s)) << s.log("a");
  std::this_thread::sleep_for(300ms);  // the checkpoint is renamed right after the batch is sent
  a->signal(SIGKILL);
  ASSERT_EQ(a->wait(20s), 128 + SIGKILL);

  auto b = s.start("b");
  ASSERT_TRUE(waitFor(
      [&] { return s.log("b").find("re-primed from the journal") != std::string::npos; }, 60s))
      << s.log("b");
  s.push(stream, cut, stream.packets.size());
  ASSERT_TRUE(waitFor([&] { return allOut(sub, stream.samples, stream.samples - firstPart); }, 60s))
      << s.log("b");
  std::this_thread::sleep_for(300ms);
  b->signal(SIGTERM);
  ASSERT_EQ(b->wait(30s), 0) << s.log("b");
  std::this_thread::sleep_for(300ms);
  sub.stop();
  EXPECT_NE(s.log("b").find("continuing run"), std::string::npos) << s.log("b");

  const Received r = received(sub);
  EXPECT_TRUE(r.contiguous);
  EXPECT_EQ(r.runIds.size(), 1u);
  EXPECT_EQ(r.quality.size(), stream.samples);
  EXPECT_EQ(r.segmentStarts,
            (std::vector<std::string>{"first", "after_idle_flush", "rate_change"}));
  EXPECT_EQ(r.events.at(v1::SEGMENT_END), 3);
}

TEST(StaffdIdleFlush, AnIdleFlushNotLongerThanTheReorderTimeoutIsRefused) {
  Rig s("", "reorder_timeout_s: 1 idle_flush_s: 1");
  ChildProcess c({kStaffd, "--check-config", s.config}, s.dir.file("c.out"), s.dir.file("c.err"));
  EXPECT_NE(c.wait(60s), 0);
  const std::string err = transport::test::readFile(s.dir.file("c.err"));
  EXPECT_NE(err.find("idle_flush_s"), std::string::npos) << err;
  EXPECT_NE(err.find("reorder_timeout_s"), std::string::npos) << err;
}

}  // namespace
}  // namespace staff
