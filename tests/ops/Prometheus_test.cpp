// A real Prometheus server (Debian package `prometheus`) scrapes a Metrics instance using a
// configuration derived from the shipped deploy/prometheus/prometheus.yml; the counters read back
// through its HTTP API equal what the test set. Skipped only when the binaries are absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "ops/Metrics.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;

const std::string kShippedConfig =
    std::string(STAFF_SOURCE_DIR) + "/deploy/prometheus/prometheus.yml";
constexpr const char* kPrometheus = "/usr/bin/prometheus";
constexpr const char* kPromtool = "/usr/bin/promtool";

// Replaces the one occurrence of `from`; false when it is not there (the shipped file changed
// form).
bool replaceOnce(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos || text.find(from, at + 1) != std::string::npos) return false;
  text.replace(at, from.size(), to);
  return true;
}

// The value of the first sample of an instant query, as Prometheus prints it ("7"); empty if none.
std::string queryValue(std::uint16_t port, const std::string& promql) {
  const auto r = test::httpGet(port, "/api/v1/query?query=" + test::urlEncode(promql));
  if (r.status != 200) return "";
  const auto at = r.body.find("\"value\":[");
  if (at == std::string::npos) return "";
  const auto open = r.body.find(",\"", at);
  const auto close = r.body.find('"', open + 2);
  if (open == std::string::npos || close == std::string::npos) return "";
  return r.body.substr(open + 2, close - open - 2);
}

TEST(Prometheus, ShippedScrapeConfigPassesPromtool) {
  if (!std::filesystem::exists(kPromtool))
    GTEST_SKIP() << kPromtool << " not installed (Debian package prometheus)";
  test::TempDir dir;
  test::ChildProcess p({kPromtool, "check", "config", kShippedConfig}, dir.file("out"),
                       dir.file("err"));
  EXPECT_EQ(p.wait(30s), 0) << test::readFile(dir.file("out")) << test::readFile(dir.file("err"));
}

TEST(Prometheus, RealServerScrapesTheCountersWeSet) {
  if (!std::filesystem::exists(kPrometheus))
    GTEST_SKIP() << kPrometheus
                 << " not installed (Debian package prometheus): no real scrape tested";
  MetricsConfig mc;
  mc.address = "127.0.0.1:0";
  mc.calibrationId = "cafe01";
  Metrics metrics(mc);
  ASSERT_GT(metrics.boundPort(), 0);
  for (int i = 0; i < 7; ++i) metrics.packetReceived(3, telemetry::PacketKind::kScience);
  for (int i = 0; i < 4; ++i) metrics.packetRejected(telemetry::RejectReason::kCrc);
  metrics.missingSamples(3, 250);

  test::TempDir dir;
  std::string config = test::readFile(kShippedConfig);
  ASSERT_TRUE(replaceOnce(config, "\"127.0.0.1:9464\"",
                          "\"127.0.0.1:" + std::to_string(metrics.boundPort()) + "\""))
      << "the shipped config no longer names the target 127.0.0.1:9464";
  ASSERT_TRUE(replaceOnce(config, "scrape_interval: 5s", "scrape_interval: 1s"))
      << "the shipped config no longer says scrape_interval: 5s";
  const std::string configPath = dir.file("prometheus.yml");
  std::ofstream(configPath) << config;
  const std::uint16_t port = test::freeLoopbackPort();
  test::ChildProcess prometheus(
      {kPrometheus, "--config.file=" + configPath, "--storage.tsdb.path=" + dir.file("tsdb"),
       "--web.listen-address=127.0.0.1:" + std::to_string(port), "--log.level=warn"},
      dir.file("prometheus.out"), dir.file("prometheus.err"));
  ASSERT_TRUE(
      test::waitFor([&] { return test::httpGet(port, "/-/ready", 1000).status == 200; }, 30s))
      << test::readFile(dir.file("prometheus.err"));

  auto waitForValue = [&](const std::string& promql, const std::string& expected) {
    return test::waitFor([&] { return queryValue(port, promql) == expected; }, 30s);
  };
  EXPECT_TRUE(waitForValue("up{job=\"staffd\"}", "1")) << queryValue(port, "up");
  EXPECT_TRUE(
      waitForValue("staff_packets_received_total{job=\"staffd\",sc=\"3\",kind=\"science\"}", "7"));
  EXPECT_TRUE(waitForValue("sum(staff_packets_rejected_total{reason=\"crc\"})", "4"));
  EXPECT_TRUE(waitForValue("sum(staff_packets_rejected_total{reason=\"duplicate\"})",
                           "0"));  // pre-created zero
  EXPECT_TRUE(waitForValue("staff_missing_samples_total{sc=\"3\"}", "250"));
  EXPECT_TRUE(
      waitForValue("staff_build_info{calibration_id=\"cafe01\",service=\"staff-sc\"}", "1"));
  // Later scrapes follow the counters.
  for (int i = 0; i < 5; ++i) metrics.packetReceived(3, telemetry::PacketKind::kScience);
  EXPECT_TRUE(waitForValue("staff_packets_received_total{sc=\"3\",kind=\"science\"}", "12"));
  prometheus.signal(SIGTERM);
  EXPECT_TRUE(prometheus.wait(20s).has_value());
}

}  // namespace
}  // namespace staff::transport
