// Tests of transport/Metrics: fixed names and labels, pre-created zeros, values in the text
// exposition, and the HTTP endpoints /metrics, /healthz, /readyz.
#include "ops/Metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <thread>

#include "core/Error.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using test::httpGet;

// The value of the sample line `series` (name{labels}) in a text exposition; nullopt if absent.
std::optional<double> sampleValue(const std::string& text, const std::string& series) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return std::nullopt;
}

MetricsConfig noHttp() {
  MetricsConfig c;
  c.http = HttpEndpoint::kNone;
  c.version = "1.2.3";
  c.calibrationId = "abc123";
  return c;
}

TEST(Metrics, EveryRejectionReasonAndSpacecraftStartsAtZero) {
  Metrics m(noHttp());
  const std::string text = m.scrape();
  for (std::size_t r = 0; r < telemetry::kRejectReasonCount; ++r) {
    const std::string reason(telemetry::rejectReasonName(static_cast<telemetry::RejectReason>(r)));
    for (int sc = 0; sc <= 4; ++sc)
      EXPECT_EQ(sampleValue(text, "staff_packets_rejected_total{reason=\"" + reason + "\",sc=\"" +
                                      std::to_string(sc) + "\"}"),
                0.0)
          << reason << sc;
  }
  for (int sc = 1; sc <= 4; ++sc) {
    const std::string s = std::to_string(sc);
    for (const char* kind : {"science", "sun_pulse", "attitude", "fgm"})
      EXPECT_EQ(sampleValue(text, "staff_packets_received_total{kind=\"" + std::string(kind) +
                                      "\",sc=\"" + s + "\"}"),
                0.0)
          << sc << kind;
    EXPECT_EQ(sampleValue(text, "staff_samples_decoded_total{sc=\"" + s + "\"}"), 0.0);
    EXPECT_EQ(sampleValue(text, "staff_segments_total{sc=\"" + s + "\"}"), 0.0);
    EXPECT_EQ(sampleValue(text, "staff_missing_samples_total{sc=\"" + s + "\"}"), 0.0);
    EXPECT_EQ(sampleValue(text, "staff_prepared_blocks_total{sc=\"" + s + "\"}"), 0.0);
    EXPECT_EQ(sampleValue(text, "staff_queue_depth{sc=\"" + s + "\"}"), 0.0);
    EXPECT_EQ(sampleValue(text, "staff_samples_published_total{frame=\"sr2\",sc=\"" + s + "\"}"),
              0.0);
    EXPECT_EQ(sampleValue(text, "staff_publish_dropped_total{topic=\"staff.sc" + s + ".wf.sr2\"}"),
              0.0);
  }
  EXPECT_EQ(sampleValue(text, "staff_publish_dropped_total{topic=\"staff.status\"}"), 0.0);
  EXPECT_EQ(sampleValue(text, "staff_build_info{calibration_id=\"abc123\",version=\"1.2.3\"}"),
            1.0);
  // Unknown until set: NaN for every configured spacecraft (1..4 when none is given), so that an
  // alert sees a spacecraft silent since the start; receiving 0; not ready yet.
  for (int sc = 1; sc <= 4; ++sc) {
    const std::string s = std::to_string(sc);
    for (const char* name : {"staff_spin_period_seconds", "staff_dc_spin_plane_field_tesla",
                             "staff_last_packet_timestamp_seconds"}) {
      const auto v = sampleValue(text, std::string(name) + "{sc=\"" + s + "\"}");
      ASSERT_TRUE(v.has_value()) << name << sc;
      EXPECT_TRUE(std::isnan(*v)) << name << sc;
    }
    EXPECT_EQ(sampleValue(text, "staff_spacecraft_receiving{sc=\"" + s + "\"}"), 0.0);
  }
  EXPECT_EQ(sampleValue(text, "staff_ready"), 0.0);
  EXPECT_GT(sampleValue(text, "process_start_time_seconds").value_or(0), 1.6e9);
  EXPECT_GT(sampleValue(text, "process_open_fds").value_or(0), 2.0);
  EXPECT_GT(sampleValue(text, "process_max_fds").value_or(0), 2.0);
  EXPECT_GT(sampleValue(text, "process_virtual_memory_bytes").value_or(0), 1e6);
  EXPECT_GT(sampleValue(text, "process_resident_memory_bytes").value_or(0), 1e5);
  EXPECT_TRUE(sampleValue(text, "process_cpu_seconds_total").has_value());
  EXPECT_EQ(sampleValue(text, "staff_processing_latency_seconds_count"), 0.0);
}

TEST(Metrics, ValuesAppearUnderTheFixedNames) {
  Metrics m(noHttp());
  for (int i = 0; i < 7; ++i) m.packetReceived(2, telemetry::PacketKind::kScience);
  m.packetReceived(2, telemetry::PacketKind::kAttitude);
  m.packetRejected(telemetry::RejectReason::kCrc);
  m.packetRejected(telemetry::RejectReason::kCrc);
  m.packetRejected(telemetry::RejectReason::kDuplicate, 2);
  m.packetRejected(telemetry::RejectReason::kCrc, 9);  // outside 1..4: created on first use
  m.spacecraftReceiving(2, true);
  m.calibrationInfo(2, "hbr", "c0ffee");
  m.inputPeersKnown("tcp://127.0.0.1:5555");
  m.inputConnected("tcp://127.0.0.1:5555");
  m.inputConnected("tcp://127.0.0.1:5555");
  m.inputDisconnected("tcp://127.0.0.1:5555");
  m.setReady(true);
  m.samplesDecoded(2, 175);
  m.samplesPublished(2, "sr2", 150);
  m.samplesPublished(2, "gse", 100);
  m.segmentStarted(2);
  m.missingSamples(2, 25);
  m.publishDropped("staff.sc2.wf.sr2", 3);
  m.publishDropped("custom.topic", 1);
  m.queueDepth(2, 17);
  m.processingLatency(0.003);
  m.processingLatency(0.2);
  m.spinPeriod(2, 4.02);
  m.dcBPerp(2, 31.5);
  m.lastPacketTimestamp(2, 1.7e9);
  m.packetReceived(7, telemetry::PacketKind::kSunPulse);  // outside 1..4: created on first use
  m.setCalibrationId("def456");
  const std::string t = m.scrape();
  EXPECT_EQ(sampleValue(t, "staff_packets_received_total{kind=\"science\",sc=\"2\"}"), 7.0);
  EXPECT_EQ(sampleValue(t, "staff_packets_received_total{kind=\"attitude\",sc=\"2\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_packets_received_total{kind=\"sun_pulse\",sc=\"7\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_packets_rejected_total{reason=\"crc\",sc=\"0\"}"), 2.0);
  EXPECT_EQ(sampleValue(t, "staff_packets_rejected_total{reason=\"crc\",sc=\"9\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_packets_rejected_total{reason=\"duplicate\",sc=\"2\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_spacecraft_receiving{sc=\"2\"}"), 1.0);
  EXPECT_EQ(
      sampleValue(t, "staff_calibration_info{calibration_id=\"c0ffee\",rate=\"hbr\",sc=\"2\"}"),
      1.0);
  EXPECT_EQ(sampleValue(t, "staff_input_peers{input=\"tcp://127.0.0.1:5555\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_input_connections_total"), 2.0);
  EXPECT_EQ(sampleValue(t, "staff_ready"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_samples_decoded_total{sc=\"2\"}"), 175.0);
  EXPECT_EQ(sampleValue(t, "staff_samples_published_total{frame=\"sr2\",sc=\"2\"}"), 150.0);
  EXPECT_EQ(sampleValue(t, "staff_samples_published_total{frame=\"gse\",sc=\"2\"}"), 100.0);
  EXPECT_EQ(sampleValue(t, "staff_segments_total{sc=\"2\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_missing_samples_total{sc=\"2\"}"), 25.0);
  EXPECT_EQ(sampleValue(t, "staff_publish_dropped_total{topic=\"staff.sc2.wf.sr2\"}"), 3.0);
  EXPECT_EQ(sampleValue(t, "staff_publish_dropped_total{topic=\"custom.topic\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_queue_depth{sc=\"2\"}"), 17.0);
  EXPECT_EQ(sampleValue(t, "staff_spin_period_seconds{sc=\"2\"}"), 4.02);
  EXPECT_DOUBLE_EQ(sampleValue(t, "staff_dc_spin_plane_field_tesla{sc=\"2\"}").value_or(0),
                   31.5e-9);  // base unit
  EXPECT_EQ(sampleValue(t, "staff_last_packet_timestamp_seconds{sc=\"2\"}"), 1.7e9);
  EXPECT_EQ(sampleValue(t, "staff_processing_latency_seconds_count"), 2.0);
  EXPECT_EQ(sampleValue(t, "staff_processing_latency_seconds_bucket{le=\"0.0001\"}"), 0.0);
  EXPECT_EQ(sampleValue(t, "staff_processing_latency_seconds_bucket{le=\"0.005\"}"), 1.0);
  EXPECT_EQ(sampleValue(t, "staff_processing_latency_seconds_bucket{le=\"10\"}"), 2.0);
  EXPECT_EQ(sampleValue(t, "staff_build_info{calibration_id=\"def456\",version=\"1.2.3\"}"), 1.0);
  EXPECT_FALSE(sampleValue(t, "staff_build_info{calibration_id=\"abc123\",version=\"1.2.3\"}"));
  EXPECT_NE(t.find("# TYPE staff_processing_latency_seconds histogram"), std::string::npos);
  EXPECT_NE(t.find("# TYPE staff_packets_received_total counter"), std::string::npos);
}

TEST(Metrics, LatencyBucketsSpanATenthOfAMillisecondToTenSecondsDenseAroundFiveMs) {
  const auto& b = Metrics::latencyBuckets();
  EXPECT_DOUBLE_EQ(b.front(), 1e-4);
  EXPECT_DOUBLE_EQ(b.back(), 10.0);
  EXPECT_TRUE(std::is_sorted(b.begin(), b.end()));
  // At most 2 ms wide up to 10 ms: a p99 near the 5 ms target is read to within a millisecond.
  for (std::size_t i = 1; i < b.size() && b[i] <= 1e-2; ++i)
    EXPECT_LE(b[i] - b[i - 1], 2e-3 + 1e-12) << b[i];
}

TEST(Metrics, ConcurrentUpdatesAreAllCounted) {
  Metrics m(noHttp());
  constexpr int kThreads = 4, kEach = 20000;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&m, t] {
      for (int i = 0; i < kEach; ++i) {
        m.packetReceived(1 + t % 2, telemetry::PacketKind::kScience);
        m.publishDropped("staff.sc1.event", 1);
        m.spinPeriod(3, 4.0);
      }
    });
  for (auto& th : threads) th.join();
  const std::string t = m.scrape();
  EXPECT_EQ(sampleValue(t, "staff_packets_received_total{kind=\"science\",sc=\"1\"}"), 2.0 * kEach);
  EXPECT_EQ(sampleValue(t, "staff_packets_received_total{kind=\"science\",sc=\"2\"}"), 2.0 * kEach);
  EXPECT_EQ(sampleValue(t, "staff_publish_dropped_total{topic=\"staff.sc1.event\"}"),
            1.0 * kThreads * kEach);
}

TEST(Metrics, HttpEndpoints) {
  MetricsConfig c;
  c.address = "127.0.0.1:0";
  Metrics m(c);
  ASSERT_GT(m.boundPort(), 0);
  m.packetRejected(telemetry::RejectReason::kApid);
  auto r = httpGet(m.boundPort(), "/metrics");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(sampleValue(r.body, "staff_packets_rejected_total{reason=\"apid\",sc=\"0\"}"), 1.0);
  EXPECT_EQ(httpGet(m.boundPort(), "/healthz").status, 200);
  EXPECT_EQ(httpGet(m.boundPort(), "/healthz").body, "ok\n");
  EXPECT_EQ(httpGet(m.boundPort(), "/readyz").status, 503);
  m.setReady(true);
  EXPECT_EQ(httpGet(m.boundPort(), "/readyz").status, 200);
  m.setReady(false);
  EXPECT_EQ(httpGet(m.boundPort(), "/readyz").status, 503);
  EXPECT_EQ(httpGet(m.boundPort(), "/nothing").status, 404);
}

TEST(Metrics, SetUnhealthyMakesHealthz503WithTheFirstReason) {
  MetricsConfig c;
  c.address = "127.0.0.1:0";
  Metrics m(c);
  ASSERT_EQ(httpGet(m.boundPort(), "/healthz").status, 200);
  m.setUnhealthy("publisher failed: zmq_send: simulated socket error");
  m.setUnhealthy("a second reason");
  EXPECT_FALSE(m.healthy());
  const auto r = httpGet(m.boundPort(), "/healthz");
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(r.body, "unhealthy: publisher failed: zmq_send: simulated socket error\n");
}

TEST(Metrics, BadAddressesAreConfigErrorsAndABusyPortFails) {
  auto make = [](const std::string& address) {
    MetricsConfig c;
    c.address = address;
    Metrics m(c);
  };
  EXPECT_THROW(make("9464"), core::ConfigError);
  EXPECT_THROW(make("127.0.0.1:99999"), core::ConfigError);
  EXPECT_THROW(make("127.0.0.1:port"), core::ConfigError);
  MetricsConfig c;
  c.address = "127.0.0.1:0";
  Metrics first(c);
  EXPECT_THROW(make("127.0.0.1:" + std::to_string(first.boundPort())), std::runtime_error);
}

}  // namespace
}  // namespace staff::transport
