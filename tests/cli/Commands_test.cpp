// Tests of the staff replay, record and tap subcommands as processes over loopback tcp and ipc:
// replay -> record gives identical files (with and without rotation, ended by --count or SIGTERM),
// and tap reports sequence gaps and first_sample_index discontinuities.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>

#include "journal/FileReplaySource.hpp"
#include "net/Publisher.hpp"
#include "staff/v1/messages.pb.h"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;
using test::ChildProcess;
using test::TempDir;

const std::string kStaff = STAFF_CLI;

struct ProcessRun {
  std::optional<int> status;
  std::string out, err;
};

ProcessRun runToEnd(const TempDir& dir, const std::string& name,
                    const std::vector<std::string>& argv, std::chrono::milliseconds timeout = 30s) {
  ProcessRun r;
  {
    ChildProcess p(argv, dir.file(name + ".out"), dir.file(name + ".err"));
    r.status = p.wait(timeout);
  }
  r.out = test::readFile(dir.file(name + ".out"));
  r.err = test::readFile(dir.file(name + ".err"));
  return r;
}

std::string lastLine(const std::string& text) {
  auto end = text.find_last_not_of('\n');
  if (end == std::string::npos) return "";
  auto start = text.rfind('\n', end);
  return text.substr(start == std::string::npos ? 0 : start + 1,
                     end - (start == std::string::npos ? 0 : start + 1) + 1);
}

TEST(StaffReplayRecord, RoundTripOverIpcGivesAnIdenticalFile) {
  TempDir dir;
  const auto packets = test::makeStream(200);
  const std::string input = dir.file("in.raw"), output = dir.file("out.raw");
  test::writeBytes(input, test::concatenate(packets));
  const std::string endpoint = dir.ipc("daemon");
  ChildProcess record({kStaff, "record", "--from", endpoint, "--out", output, "--count",
                       std::to_string(packets.size())},
                      dir.file("record.out"), dir.file("record.err"));
  const ProcessRun replay =
      runToEnd(dir, "replay", {kStaff, "replay", input, "--to", endpoint, "--speed", "max"});
  ASSERT_EQ(replay.status, 0) << replay.err;
  EXPECT_NE(lastLine(replay.err).find("\"packets\":" + std::to_string(packets.size())),
            std::string::npos)
      << replay.err;
  ASSERT_EQ(record.wait(20s), 0) << test::readFile(dir.file("record.err"));
  EXPECT_EQ(test::readBytes(output), test::readBytes(input));
  EXPECT_NE(
      test::readFile(dir.file("record.err")).find("\"packets\":" + std::to_string(packets.size())),
      std::string::npos);
}

TEST(StaffReplayRecord, RoundTripOverTcpWithRotationEndedBySigterm) {
  TempDir dir;
  const auto packets = test::makeStream(300);
  const auto bytes = test::concatenate(packets);
  const std::string input = dir.file("in.raw"), output = dir.file("rec.raw");
  test::writeBytes(input, bytes);
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(test::freeLoopbackPort());
  ChildProcess record(
      {kStaff, "record", "--from", endpoint, "--out", output, "--rotate-mb", "0.01"},
      dir.file("record.out"), dir.file("record.err"));
  const ProcessRun replay =
      runToEnd(dir, "replay", {kStaff, "replay", input, "--to", endpoint, "--speed", "max"});
  ASSERT_EQ(replay.status, 0) << replay.err;
  // Wait until everything is on disk (flushed at least once a second), then stop it as an operator
  // would.
  auto recorded = [&] {
    std::uintmax_t total = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path()))
      if (e.path().filename().string().rfind("rec.raw", 0) == 0) total += e.file_size();
    return total;
  };
  ASSERT_TRUE(test::waitFor([&] { return recorded() == bytes.size(); }, 10s)) << recorded();
  record.signal(SIGTERM);
  ASSERT_EQ(record.wait(10s), 0) << test::readFile(dir.file("record.err"));
  const std::string err = test::readFile(dir.file("record.err"));
  EXPECT_NE(err.find("\"stopped_by_signal\":true"), std::string::npos) << err;

  std::vector<std::uint8_t> joined;
  int files = 0;
  for (;; ++files) {
    const std::string name = files == 0 ? output : output + "." + std::to_string(files);
    if (!std::filesystem::exists(name)) break;
    const auto part = test::readBytes(name);
    EXPECT_LE(part.size(), 10486u) << name;  // 0.01 MiB, never a split packet
    joined.insert(joined.end(), part.begin(), part.end());
  }
  EXPECT_GT(files, 3);
  EXPECT_EQ(joined, bytes);
}

TEST(StaffRecord, SubscriberModeTakesTheLastFrameOfEachMessage) {
  TempDir dir;
  PublisherConfig c = PublisherConfig::defaults();
  c.endpoint = dir.ipc("pub");
  Publisher pub(c);
  const auto packets = test::makeStream(20);
  const std::string output = dir.file("sub.raw");
  ChildProcess record({kStaff, "record", "--from", pub.endpoint(), "--sub", "--subscribe", "gs1",
                       "--out", output, "--count", std::to_string(packets.size())},
                      dir.file("record.out"), dir.file("record.err"));
  ASSERT_TRUE(test::waitFor([&] { return pub.stats().subscriptions >= 1; }, 10s));
  for (const auto& p : packets) {
    pub.publish("gs2", std::string(64, 'x'));  // another station: not subscribed
    pub.publish("gs1", std::string(p.begin(), p.end()));
  }
  ASSERT_EQ(record.wait(20s), 0) << test::readFile(dir.file("record.err"));
  EXPECT_EQ(test::readBytes(output), test::concatenate(packets));
}

TEST(StaffReplay, StartAndStopBoundsOnTheCommandLine) {
  TempDir dir;
  constexpr std::int64_t t0 = 800'000'000'000'000'000LL;
  const auto packets = test::makeStream(30, t0);
  const std::string input = dir.file("in.raw"), output = dir.file("out.raw");
  test::writeBytes(input, test::concatenate(packets));
  std::vector<std::uint8_t> expected;
  std::size_t count = 0;
  for (const auto& p : packets) {
    const auto t = *trustedPacketTime(p);
    if (t >= t0 + 10 * core::kNsPerSecond && t < t0 + 20 * core::kNsPerSecond) {
      expected.insert(expected.end(), p.begin(), p.end());
      ++count;
    }
  }
  const std::string endpoint = dir.ipc("d");
  ChildProcess record(
      {kStaff, "record", "--from", endpoint, "--out", output, "--count", std::to_string(count)},
      dir.file("record.out"), dir.file("record.err"));
  const ProcessRun replay = runToEnd(dir, "replay",
                                     {kStaff, "replay", input, "--to", endpoint, "--speed", "max",
                                      "--start", std::to_string(t0 + 10 * core::kNsPerSecond),
                                      "--stop", std::to_string(t0 + 20 * core::kNsPerSecond)});
  ASSERT_EQ(replay.status, 0) << replay.err;
  EXPECT_NE(
      lastLine(replay.err).find("\"out_of_bounds\":" + std::to_string(packets.size() - count)),
      std::string::npos)
      << replay.err;
  ASSERT_EQ(record.wait(20s), 0) << test::readFile(dir.file("record.err"));
  EXPECT_EQ(test::readBytes(output), expected);
}

TEST(StaffRecord, RefusesToOverwriteAnExistingFile) {
  TempDir dir;
  test::writeBytes(dir.file("x.raw"), {1, 2, 3});
  const ProcessRun r =
      runToEnd(dir, "rec", {kStaff, "record", "--from", dir.ipc("s"), "--out", dir.file("x.raw")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("exists"), std::string::npos);
  EXPECT_EQ(test::readBytes(dir.file("x.raw")).size(), 3u);
}

TEST(StaffReplay, BadArgumentsAreUsageErrors) {
  TempDir dir;
  EXPECT_EQ(runToEnd(dir, "a", {kStaff, "replay", "file.raw"}).status, 2);  // no --to
  EXPECT_EQ(
      runToEnd(dir, "b", {kStaff, "replay", "f", "--to", "ipc:///x", "--speed", "fast"}).status, 2);
}

// --sc takes a spacecraft number and nothing else: a usage error (exit 2) that names the value,
// before any file is opened (the file here does not exist).
TEST(StaffCalibrateMonitors, ABadSpacecraftNumberIsAUsageError) {
  TempDir dir;
  for (const std::string command : {"calibrate", "monitors"}) {
    for (const std::string value : {"x", "0", "1x", ""}) {
      const ProcessRun r =
          runToEnd(dir, command + value,
                   {kStaff, command, dir.file("none.dwp"), "--config", "c", "--sc", value});
      EXPECT_EQ(r.status, 2) << command << " --sc '" << value << "': " << r.err;
      EXPECT_NE(r.err.find("--sc wants a spacecraft number (1, 2, ...), got '" + value + "'"),
                std::string::npos)
          << r.err;
    }
  }
}

std::string waveform(std::uint64_t seq, std::uint64_t firstIndex, int n) {
  v1::WaveformBlock b;
  auto* h = b.mutable_header();
  h->set_schema_version(1);
  h->set_spacecraft(2);
  h->set_rate(v1::NBR);
  h->set_mode(v1::REPLAY);
  h->set_run_id("run-a");
  h->set_sequence(seq);
  h->set_first_sample_index(firstIndex);
  b.set_frame(v1::SR2);
  for (int i = 0; i < n; ++i) {
    b.add_tt2000_ns(i);
    b.add_bx_nt(i);
    b.add_by_nt(-i);
    b.add_bz_nt(0.25 * i);
    b.add_quality(0);
  }
  return b.SerializeAsString();
}

TEST(StaffTap, ReportsSequenceGapsAndIndexDiscontinuities) {
  TempDir dir;
  PublisherConfig c = PublisherConfig::defaults();
  c.endpoint = dir.ipc("out");
  Publisher pub(c);
  ChildProcess tap({kStaff, "tap", pub.endpoint(), "--topic", "staff.sc2.", "--count", "6"},
                   dir.file("tap.out"), dir.file("tap.err"));
  ASSERT_TRUE(test::waitFor([&] { return pub.stats().subscriptions >= 1; }, 10s));
  // wf.sr2: sequences 0 1 2 5 (2 missing), indices 0+10, 10+10, 25 (5 skipped), 35.
  pub.publish("staff.sc2.wf.sr2", waveform(0, 0, 10));
  pub.publish("staff.sc2.wf.sr2", waveform(1, 10, 10));
  pub.publish("staff.sc2.wf.sr2", waveform(2, 25, 10));
  pub.publish("staff.sc2.wf.sr2", waveform(5, 35, 10));
  pub.publish("staff.sc1.wf.sr2", waveform(0, 0, 10));  // not subscribed
  v1::Event e;
  e.mutable_header()->set_run_id("run-a");
  e.mutable_header()->set_spacecraft(2);
  e.set_kind(v1::GAP);
  e.set_missing_samples(5);
  pub.publish("staff.sc2.event", e.SerializeAsString());
  e.mutable_header()->set_sequence(1);
  pub.publish("staff.sc2.event", e.SerializeAsString());
  ASSERT_EQ(tap.wait(20s), 0);
  const std::string out = test::readFile(dir.file("tap.out"));
  const std::string err = test::readFile(dir.file("tap.err"));
  EXPECT_NE(
      out.find("staff.sc2.wf.sr2 seq=5 sc=2 rate=NBR mode=REPLAY run=run-a first_sample_index=35"),
      std::string::npos)
      << out;
  EXPECT_NE(out.find("staff.sc2.event seq=1"), std::string::npos) << out;
  EXPECT_NE(out.find("kind=GAP missing_samples=5"), std::string::npos) << out;
  EXPECT_EQ(out.find("staff.sc1"), std::string::npos);
  EXPECT_NE(err.find("staff.sc2.wf.sr2: sequence gap 2 -> 5 (2 missing)"), std::string::npos)
      << err;
  EXPECT_NE(err.find("first_sample_index 25, expected 20 (+5)"), std::string::npos) << err;
  const std::string summary = lastLine(err);
  EXPECT_NE(summary.find("\"messages\":6"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"by_topic\":{\"staff.sc2.event\":2,\"staff.sc2.wf.sr2\":4}"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("\"sequence_gaps\":1"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"missing_messages\":2"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"index_discontinuities\":1"), std::string::npos) << summary;
}

TEST(StaffTap, CsvPrintsOneRowPerSampleAndARepeatIsNotAGap) {
  TempDir dir;
  PublisherConfig c = PublisherConfig::defaults();
  c.endpoint = "tcp://127.0.0.1:*";
  Publisher pub(c);
  ChildProcess tap({kStaff, "tap", pub.endpoint(), "--csv", "--count", "3"}, dir.file("tap.out"),
                   dir.file("tap.err"));
  ASSERT_TRUE(test::waitFor([&] { return pub.stats().subscriptions >= 1; }, 10s));
  pub.publish("staff.sc2.wf.sr2", waveform(7, 100, 3));
  pub.publish("staff.sc2.wf.sr2", waveform(7, 100, 3));  // a re-send: same sequence
  pub.publish("staff.sc2.wf.sr2", waveform(8, 103, 2));
  ASSERT_EQ(tap.wait(20s), 0);
  const std::string out = test::readFile(dir.file("tap.out"));
  EXPECT_EQ(out.rfind("topic,sc,sequence,sample_index,tt2000_ns,bx_nt,by_nt,bz_nt,quality\n", 0),
            0u)
      << out;
  EXPECT_NE(out.find("staff.sc2.wf.sr2,2,7,101,1,1,-1,0.25,0\n"), std::string::npos) << out;
  EXPECT_NE(out.find("staff.sc2.wf.sr2,2,8,104,1,1,-1,0.25,0\n"), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1 + 3 + 2);  // the repeat adds no rows
  const std::string summary = lastLine(test::readFile(dir.file("tap.err")));
  EXPECT_NE(summary.find("\"sequence_gaps\":0"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"repeats_by_topic\":{\"staff.sc2.wf.sr2\":1}"), std::string::npos)
      << summary;
  EXPECT_NE(summary.find("\"index_discontinuities\":0"), std::string::npos) << summary;
}

}  // namespace
}  // namespace staff::transport
