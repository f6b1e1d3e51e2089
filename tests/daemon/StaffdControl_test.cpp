// Replay control (issue 16 item 4) with the real staffd and `staff control`: a paced replay is
// paused (no new waveform for 2 s), resumed (indices contiguous), sought back (a new segment,
// reason seek; indices keep growing, none published twice) and forward (skips), sped up to max
// (it ends); `staff control ... status` prints the position; a live daemon answers status only,
// and a malformed request gets an error reply.
#include <gtest/gtest.h>
#include <zmq.h>

#include <fstream>
#include <set>

#include "StaffdClients.hpp"
#include "core/Time.hpp"
#include "journal/FileReplaySource.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "staff/v1/control.pb.h"
#include "support/TestSupport.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;
using cd = std::complex<double>;

constexpr const char* kStaffd = STAFFD_BIN;
constexpr const char* kStaff = STAFF_CLI;
constexpr std::int64_t kS = core::kNsPerSecond;

struct ControlRun {
  int status = -1;
  std::string out, err;
};

// `staff control ENDPOINT ARGS...`, its exit status and output (files NAME.out, NAME.err in dir).
ControlRun staffControl(const TempDir& dir, const std::string& endpoint,
                        const std::vector<std::string>& args, const std::string& name) {
  std::vector<std::string> argv{kStaff, "control", endpoint};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess c(argv, dir.file(name + ".out"), dir.file(name + ".err"));
  ControlRun r;
  r.status = c.wait(30s).value_or(-1);
  r.out = transport::test::readFile(dir.file(name + ".out"));
  r.err = transport::test::readFile(dir.file(name + ".err"));
  return r;
}

struct Rig {
  TempDir dir;
  std::string out = dir.ipc("out"), control = dir.ipc("ctl");
  std::string config = dir.file("staffd.textproto");
  std::string file = dir.file("stream.dwp");
  pipeline::testing::StreamSpec spec;
  pipeline::testing::StreamOut stream;
  Rig() {
    spec.segments = {{core::BitRate::kNbr, 600.0, 0.0}};  // 60 s at 10x: never ends by itself here
    spec.tones = {{Eigen::Vector3cd(cd(25, 0), cd(-10, 0), cd(5, 0)), 0.0}};
    stream = pipeline::testing::makeStream(spec, frames::FrameChain{frames::FrameChainConfig{}});
    transport::test::writeBytes(file, transport::test::concatenate(stream.packets));
    std::ofstream(config) << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                          << "/config/transfer-functions\" }\n"
                          << "spacecraft { id: 1 }\n"
                          << "output { endpoint: \"" << out
                          << "\" status_interval_s: 0.2 send_high_water_mark: 0 }\n"
                          // Would end a live segment within the pause below; a replay has none.
                          << "tracker { reorder_timeout_s: 0.2 idle_flush_s: 0.5 }\n";
  }
  ControlRun control_(const std::vector<std::string>& args, const std::string& name) {
    return staffControl(dir, control, args, name);
  }
};

// The SR2 waveform blocks received so far.
std::vector<v1::WaveformBlock> blocks(test::CollectingSub& sub) {
  return test::parseAll<v1::WaveformBlock>(sub.payloads("staff.sc1.wf.sr2"));
}

std::vector<v1::Event> events(test::CollectingSub& sub) {
  return test::parseAll<v1::Event>(sub.payloads("staff.sc1.event"));
}

TEST(StaffdControl, PauseResumeSeekAndSpeedOfAReplay) {
  Rig rig;
  ChildProcess d({kStaffd, "--replay", rig.file, "--speed", "10", "--config", rig.config,
                  "--no-metrics", "--control", rig.control},
                 rig.dir.file("d.out"), rig.dir.file("d.err"));
  test::CollectingSub sub(rig.out);
  // The first block comes once the deconvolver holds a kernel (41 s of NBR, 4 s at 10x): the
  // subscriber is connected long before.
  ASSERT_TRUE(waitFor([&] { return blocks(sub).size() >= 4; }, 60s))
      << transport::test::readFile(rig.dir.file("d.err"));

  // status: the position as packet time and byte offset.
  auto r = rig.control_({"status"}, "status1");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("state: playing  speed: 10"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("input " + rig.file + ": packet 2017-01-01T00:"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("(tt2000 "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", byte "), std::string::npos) << r.out;

  // pause: no new waveform for 2 s, the position does not move.
  r = rig.control_({"pause"}, "pause");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("state: paused"), std::string::npos) << r.out;
  std::this_thread::sleep_for(200ms);  // what the publisher had queued before the reply
  const std::size_t held = blocks(sub).size();
  const std::size_t eventsHeld = events(sub).size();
  const auto posBefore = rig.control_({"status", "--json"}, "statusp1").out;
  std::this_thread::sleep_for(2s);
  EXPECT_EQ(blocks(sub).size(), held) << "waveform published while paused";
  EXPECT_EQ(events(sub).size(), eventsHeld)
      << "an event (an idle flush's SEGMENT_END?) while paused";
  const auto posAfter = rig.control_({"status", "--json"}, "statusp2").out;
  EXPECT_EQ(posBefore, posAfter);
  EXPECT_NE(posAfter.find("\"state\":\"PAUSED\""), std::string::npos) << posAfter;

  // resume: the blocks go on, contiguous.
  r = rig.control_({"resume"}, "resume");
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(waitFor([&] { return blocks(sub).size() >= held + 3; }, 30s));
  {
    const auto b = blocks(sub);
    for (std::size_t i = 1; i < b.size(); ++i) {
      EXPECT_EQ(b[i].header().first_sample_index(),
                b[i - 1].header().first_sample_index() +
                    static_cast<std::uint64_t>(b[i - 1].bx_nt_size()))
          << "block " << i;
    }
  }

  // seek back (ISO UTC): a new segment from 00:00:30, the indices going on.
  const std::int64_t lastTimeBefore = [&] {
    const auto b = blocks(sub);
    return b.back().tt2000_ns(b.back().tt2000_ns_size() - 1);
  }();
  const std::size_t beforeSeek = blocks(sub).size();
  r = rig.control_({"seek", "2017-01-01T00:00:30Z"}, "seek1");
  ASSERT_EQ(r.status, 0) << r.err << transport::test::readFile(rig.dir.file("d.err"));
  EXPECT_NE(r.out.find("read again from byte"), std::string::npos) << r.out;
  const std::int64_t target = *core::parseUtcIso("2017-01-01T00:00:30Z");
  ASSERT_LT(target, lastTimeBefore);
  // A seek segment's first block: the first sample at the target, within a packet.
  auto seekBlock = [&](std::size_t from) -> std::optional<v1::WaveformBlock> {
    const auto b = blocks(sub);
    for (std::size_t i = std::max<std::size_t>(from, 1); i < b.size(); ++i)
      if (b[i].segment() != b[i - 1].segment()) return b[i];
    return std::nullopt;
  };
  ASSERT_TRUE(waitFor([&] { return seekBlock(beforeSeek).has_value(); }, 30s));
  {
    const auto first = *seekBlock(beforeSeek);
    EXPECT_GE(first.tt2000_ns(0), target);
    EXPECT_LT(first.tt2000_ns(0), target + 2 * kS);
  }

  // seek forward (TT2000 ns): to 00:08:20.
  const std::size_t beforeForward = blocks(sub).size();
  const std::int64_t ahead = rig.spec.t0 + 500 * kS;
  r = rig.control_({"seek", std::to_string(ahead)}, "seek2");
  ASSERT_EQ(r.status, 0) << r.err;
  // Skipped forward, or read again by the index when the first pass had read past it already.
  EXPECT_TRUE(r.out.find("skipping forward from byte") != std::string::npos ||
              r.out.find("read again from byte") != std::string::npos)
      << r.out;

  // speed max: the rest at once, and staffd ends (exit 0).
  r = rig.control_({"speed", "max"}, "speed");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("speed: max"), std::string::npos) << r.out;
  ASSERT_EQ(d.wait(60s), 0) << transport::test::readFile(rig.dir.file("d.err"));
  std::this_thread::sleep_for(300ms);
  sub.stop();

  const auto b = blocks(sub);
  ASSERT_GT(b.size(), beforeForward);
  const auto fwd = seekBlock(beforeForward);
  ASSERT_TRUE(fwd.has_value());
  EXPECT_GE(fwd->tt2000_ns(0), ahead);
  EXPECT_LT(fwd->tt2000_ns(0), ahead + 2 * kS);
  // Indices: every block follows on from the previous (across both seeks), so none is published
  // twice; sequences per topic contiguous.
  std::set<std::uint64_t> seen;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (i > 0) {
      EXPECT_EQ(b[i].header().first_sample_index(),
                b[i - 1].header().first_sample_index() +
                    static_cast<std::uint64_t>(b[i - 1].bx_nt_size()));
      EXPECT_EQ(b[i].header().sequence(), b[i - 1].header().sequence() + 1);
    }
    for (int k = 0; k < b[i].bx_nt_size(); ++k)
      EXPECT_TRUE(
          seen.insert(b[i].header().first_sample_index() + static_cast<std::uint64_t>(k)).second);
  }
  // The events: SEGMENT_END before each seek's SEGMENT_START (reason seek), no GAP for a seek.
  int seekStarts = 0, gaps = 0;
  for (const auto& e : events(sub)) {
    if (e.kind() == v1::SEGMENT_START && e.reason() == "seek") ++seekStarts;
    if (e.kind() == v1::GAP) ++gaps;
  }
  EXPECT_EQ(seekStarts, 2);
  EXPECT_EQ(gaps, 0);
  // The seeks published more samples than the file holds (30 s to the pause point twice) minus
  // what the forward seek skipped: 2 segments more than without control.
  EXPECT_EQ(b.back().segment(), 3u);
}

TEST(StaffdControl, ALiveDaemonAnswersStatusOnlyAndMalformedRequestsGetAnError) {
  TempDir dir;
  const std::string config = dir.file("staffd.textproto");
  const std::string control = dir.ipc("ctl");
  std::ofstream(config) << "inputs { endpoint: \"" << dir.ipc("in") << "\" kind: PULL }\n"
                        << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                        << "/config/transfer-functions\" }\n"
                        << "spacecraft { id: 1 }\n"
                        << "output { endpoint: \"" << dir.ipc("out") << "\" }\n"
                        << "control { endpoint: \"" << control << "\" }\n";
  ChildProcess d({kStaffd, "--config", config, "--no-metrics"}, dir.file("d.out"),
                 dir.file("d.err"));
  auto run = [&](const std::vector<std::string>& args, const std::string& name) {
    return staffControl(dir, control, args, name);
  };
  ControlRun r;
  ASSERT_TRUE(waitFor(
      [&] {
        r = run({"status", "--timeout", "1"}, "status");
        return r.status != 3 || !d.running();
      },
      60s));
  ASSERT_EQ(r.status, 0) << r.err << transport::test::readFile(dir.file("d.err"));
  EXPECT_NE(r.out.find("state: live"), std::string::npos) << r.out;
  r = run({"pause"}, "pause");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("a live daemon answers status only"), std::string::npos) << r.err;
  r = run({"seek", "yesterday"}, "badseek");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("is not a time"), std::string::npos) << r.err;
  r = run({"rewind"}, "badverb");
  EXPECT_EQ(r.status, 2);
  // A malformed request straight to the socket: an error reply, and the socket goes on.
  void* ctx = zmq_ctx_new();
  void* s = zmq_socket(ctx, ZMQ_REQ);
  int zero = 0;
  zmq_setsockopt(s, ZMQ_LINGER, &zero, sizeof zero);
  zmq_connect(s, control.c_str());
  zmq_send(s, "\xff\xfe garbage", 10, 0);
  zmq_pollitem_t item{s, 0, ZMQ_POLLIN, 0};
  ASSERT_EQ(zmq_poll(&item, 1, 5000), 1);
  char buf[512];
  const int n = zmq_recv(s, buf, sizeof buf, 0);
  ASSERT_GT(n, 0);
  v1::ControlReply reply;
  ASSERT_TRUE(reply.ParseFromArray(buf, n));
  EXPECT_FALSE(reply.ok());
  EXPECT_NE(reply.error().find("not a staff.v1.ControlRequest"), std::string::npos)
      << reply.error();
  zmq_close(s);
  zmq_ctx_term(ctx);
  EXPECT_EQ(run({"status"}, "status2").status, 0);
  // No daemon: exit 3 after the timeout.
  std::vector<std::string> argv{kStaff, "control", dir.ipc("nobody"), "status", "--timeout", "0.3"};
  ChildProcess c(argv, dir.file("none.out"), dir.file("none.err"));
  EXPECT_EQ(c.wait(30s).value_or(-1), 3);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(30s), 0);
}

}  // namespace
}  // namespace staff
