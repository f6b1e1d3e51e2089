// Metrics and logs by convention (issue 16 items 6 and 7). Metrics, on a live staffd: `promtool
// check metrics` finds nothing in /metrics; the per-spacecraft gauges of every configured
// spacecraft exist from the start (NaN until known), staff_spacecraft_receiving, staff_ready,
// staff_input_peers, staff_calibration_info per spacecraft and rate, rejections by spacecraft,
// process_* series.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "StaffdClients.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "support/TestSupport.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;

constexpr const char* kStaffd = STAFFD_BIN;
constexpr const char* kPromtool = "/usr/bin/promtool";

// The value of the sample line `series` (name{labels}, labels in the exposition's order).
std::optional<double> sample(const std::string& text, const std::string& series) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  return std::nullopt;
}

TEST(StaffdMetrics, LiveExpositionPassesPromtoolAndShowsEveryConfiguredSpacecraft) {
  TempDir dir;
  const std::string in = dir.ipc("in"), out = dir.ipc("out"), config = dir.file("staffd.textproto");
  const std::uint16_t port = transport::test::freeLoopbackPort();
  std::ofstream(config) << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
                        << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                        << "/config/transfer-functions\" }\n"
                        << "spacecraft { id: 1 }\nspacecraft { id: 2 }\n"
                        << "output { endpoint: \"" << out << "\" status_interval_s: 0.2 }\n"
                        << "metrics { address: \"127.0.0.1:" << port << "\" }\n";
  ChildProcess d({kStaffd, "--config", config}, dir.file("d.out"), dir.file("d.err"));
  auto metrics = [&] { return transport::test::httpGet(port, "/metrics").body; };
  ASSERT_TRUE(
      waitFor([&] { return transport::test::httpGet(port, "/readyz", 1000).status == 200; }, 60s))
      << transport::test::readFile(dir.file("d.err"));

  // Before any packet: both spacecraft's gauges exist, unknown; nothing is receiving.
  std::string m = metrics();
  for (const char* sc : {"1", "2"}) {
    for (const char* name : {"staff_spin_period_seconds", "staff_dc_spin_plane_field_tesla",
                             "staff_last_packet_timestamp_seconds"}) {
      const auto v = sample(m, std::string(name) + "{sc=\"" + sc + "\"}");
      ASSERT_TRUE(v.has_value()) << name << sc << "\n" << m;
      EXPECT_TRUE(std::isnan(*v)) << name << sc;
    }
    EXPECT_EQ(sample(m, std::string("staff_spacecraft_receiving{sc=\"") + sc + "\"}"), 0.0);
    EXPECT_EQ(m.find(std::string("staff_spin_period_seconds{sc=\"3\"}")), std::string::npos)
        << "sc 3 is not configured";
  }
  EXPECT_EQ(sample(m, "staff_ready"), 1.0);
  EXPECT_EQ(sample(m, "staff_input_peers{input=\"" + in + "\"}"), 0.0);

  // 20 s of SC1 NBR and one packet with a bad CRC: SC1 receives, SC2 stays unknown.
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 20.0, 0.0}};
  const auto stream =
      pipeline::testing::makeStream(spec, frames::FrameChain{frames::FrameChainConfig{}});
  test::PushClient push(in);
  for (const auto& p : stream.packets) push.send(p);
  auto bad = stream.packets.front();
  bad.back() ^= 0xFF;
  push.send(bad);
  ASSERT_TRUE(waitFor(
      [&] {
        m = metrics();
        return sample(m, "staff_samples_decoded_total{sc=\"1\"}") ==
                   static_cast<double>(stream.samples) &&
               sample(m, "staff_packets_rejected_total{reason=\"crc\",sc=\"1\"}") == 1.0;
      },
      60s))
      << m;
  EXPECT_EQ(sample(m, "staff_spacecraft_receiving{sc=\"1\"}"), 1.0);
  EXPECT_EQ(sample(m, "staff_spacecraft_receiving{sc=\"2\"}"), 0.0);
  EXPECT_EQ(sample(m, "staff_input_peers{input=\"" + in + "\"}"), 1.0);
  EXPECT_FALSE(
      std::isnan(sample(m, "staff_last_packet_timestamp_seconds{sc=\"1\"}").value_or(NAN)));
  EXPECT_TRUE(std::isnan(sample(m, "staff_last_packet_timestamp_seconds{sc=\"2\"}").value_or(0)));
  int calibrationSeries = 0;
  for (std::size_t at = m.find("\nstaff_calibration_info{"); at != std::string::npos;
       at = m.find("\nstaff_calibration_info{", at + 1))
    ++calibrationSeries;
  EXPECT_EQ(calibrationSeries, 4) << "one per configured spacecraft and rate";
  EXPECT_GT(sample(m, "process_start_time_seconds").value_or(0), 1.6e9);
  EXPECT_GT(sample(m, "process_open_fds").value_or(0), 5.0);
  EXPECT_GT(sample(m, "process_cpu_seconds_total").value_or(0), 0.0);

  if (!std::filesystem::exists(kPromtool))
    GTEST_SKIP() << kPromtool << " not installed (Debian package prometheus): lint not run";
  const std::string file = dir.file("metrics.txt");
  std::ofstream(file) << m;
  ChildProcess lint({"/bin/sh", "-c", std::string(kPromtool) + " check metrics < '" + file + "'"},
                    dir.file("lint.out"), dir.file("lint.err"));
  EXPECT_EQ(lint.wait(30s), 0) << transport::test::readFile(dir.file("lint.out"))
                               << transport::test::readFile(dir.file("lint.err"));
  EXPECT_EQ(transport::test::readFile(dir.file("lint.out")) +
                transport::test::readFile(dir.file("lint.err")),
            "");
}

// Logs (issue 16 item 7): with logging.json, stderr holds only JSON objects, one a line (staffd's
// own start, signal and stop lines too), numbers as numbers, and a planned NBR/HBR switch is info.
TEST(StaffdLogs, JsonModeWritesOnlyJsonLinesWithNumbersAndPlannedModeChangesAtInfo) {
  TempDir dir;
  const std::string in = dir.ipc("in"), out = dir.ipc("out"), config = dir.file("staffd.textproto");
  std::ofstream(config) << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
                        << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                        << "/config/transfer-functions\" }\n"
                        << "spacecraft { id: 1 }\n"
                        << "output { endpoint: \"" << out << "\" status_interval_s: 0.2 }\n"
                        << "metrics { address: \"127.0.0.1:0\" }\n"
                        << "logging { json: true }\n";
  ChildProcess d({kStaffd, "--config", config}, dir.file("d.out"), dir.file("d.err"));
  test::CollectingSub sub(out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 60s))
      << transport::test::readFile(dir.file("d.err"));
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 10.0, 0.0}, {core::BitRate::kHbr, 3.0, 0.0}};
  const auto stream =
      pipeline::testing::makeStream(spec, frames::FrameChain{frames::FrameChainConfig{}});
  {
    test::PushClient push(in);
    for (const auto& p : stream.packets) push.send(p);
  }
  ASSERT_TRUE(waitFor(
      [&] {
        return transport::test::readFile(dir.file("d.err")).find("mode_change") !=
               std::string::npos;
      },
      60s))
      << transport::test::readFile(dir.file("d.err"));
  d.signal(SIGTERM);
  ASSERT_EQ(d.wait(30s), 0);
  const std::string err = transport::test::readFile(dir.file("d.err"));
  std::istringstream lines(err);
  int n = 0;
  for (std::string line; std::getline(lines, line); ++n) {
    ASSERT_FALSE(line.empty());
    EXPECT_EQ(line.front(), '{') << line;
    EXPECT_EQ(line.back(), '}') << line;
  }
  EXPECT_GT(n, 5);
  for (const char* event : {"\"event\":\"bound\"", "\"event\":\"signal\"", "\"event\":\"stopped\""})
    EXPECT_NE(err.find(event), std::string::npos) << event << "\n" << err;
  EXPECT_NE(err.find("\"level\":\"info\",\"event\":\"segment_start\",\"sc\":1,\"segment\":2,"
                     "\"reason\":\"rate_change\""),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("\"sc1_samples_decoded\":" + std::to_string(stream.samples)),
            std::string::npos)
      << err;
}

}  // namespace
}  // namespace staff
