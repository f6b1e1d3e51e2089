// staffd integration tests (issue 5 acceptance), with real sockets on loopback ipc and tcp and the
// daemon as a real process: every decoded sample published exactly once per frame and equal to
// `staff calibrate --frame sr2`; NBR -> HBR -> NBR, a gap and a late attitude reported as events
// with the libraries' flags; a real Prometheus scrape; SIGTERM mid-stream publishes everything.
#include <gtest/gtest.h>
#include <zmq.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "StaffdClients.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "staff/v1/messages.pb.h"
#include "support/TestSupport.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using cd = std::complex<double>;

constexpr const char* kStaffd = STAFFD_BIN;
constexpr const char* kStaff = STAFF_CLI;

std::string writeConfig(const TempDir& dir, const std::string& input, const std::string& output,
                        const std::string& metrics) {
  std::ostringstream c;
  c << "inputs { endpoint: \"" << input << "\" kind: PULL }\n"
    << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
    << "/config/transfer-functions\" }\n"
    << "calibration { preset: \"caa\" }\n"
    << "spacecraft { id: 1 }\n"
    << "output { endpoint: \"" << output << "\" status_interval_s: 0.2 }\n"
    << "metrics { address: \"" << metrics << "\" }\n";
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << c.str();
  return path;
}

// The stream of the tests: NBR 60 s, HBR 30 s, NBR 40 s after a 7 s gap, one lost packet in the
// first segment, the attitude only from 20 s on, a DC field and a 3 Hz wave.
pipeline::testing::StreamOut testStream() {
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 60.0, 0.0},
                   {core::BitRate::kHbr, 30.0, 0.0},
                   {core::BitRate::kNbr, 40.0, 7.0}};
  spec.dropScience = {30};
  spec.attitudeAtS = 20.0;
  spec.tones = {{Eigen::Vector3cd(cd(25, 0), cd(-10, 0), cd(5, 0)), 0.0},
                {Eigen::Vector3cd(cd(1, 0), cd(0, 1), cd(0.2, 0)), 3.0}};
  const frames::FrameChain chain{frames::FrameChainConfig{}};
  return pipeline::testing::makeStream(spec, chain);
}

struct Received {
  std::map<std::string, std::vector<std::string>> byTopic;  // payloads in arrival order
};

// A SUB socket on the daemon's output, collecting every message in a thread until stopped.
class Subscriber : public test::CollectingSub {
 public:
  using CollectingSub::CollectingSub;
  Received take() {
    stop();
    return Received{all()};
  }
};

using Pusher = test::PushClient;

using test::CsvRow;
using test::headerOf;
using test::parseAll;
inline std::vector<CsvRow> readCsv(const std::string& path) {
  return test::readCalibrateCsv(path);
}

// Starts staffd and waits for its first status message (the subscription is then in place).
struct RunningDaemon {
  TempDir dir;
  std::string in, out;
  std::uint16_t metricsPort = transport::test::freeLoopbackPort();
  std::string config;
  std::unique_ptr<ChildProcess> proc;
  std::unique_ptr<Subscriber> sub;

  explicit RunningDaemon(bool tcp = false) {
    in = tcp ? "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort())
             : dir.ipc("in");
    out = tcp ? "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort())
              : dir.ipc("out");
    config = writeConfig(dir, in, out, "127.0.0.1:" + std::to_string(metricsPort));
    proc = std::make_unique<ChildProcess>(std::vector<std::string>{kStaffd, "--config", config},
                                          dir.file("staffd.out"), dir.file("staffd.err"));
    sub = std::make_unique<Subscriber>(out);
    EXPECT_TRUE(transport::test::waitFor([&] { return sub->count("staff.status") > 0; }, 20s))
        << transport::test::readFile(dir.file("staffd.err"));
  }
  std::string log() { return transport::test::readFile(dir.file("staffd.err")); }
};

void expectContiguousSequences(const Received& r) {
  for (const auto& [topic, payloads] : r.byTopic) {
    std::uint64_t expected = 0;
    for (const auto& p : payloads) {
      const v1::Header h = headerOf(topic, p);
      EXPECT_EQ(h.sequence(), expected) << topic;
      expected = h.sequence() + 1;
    }
  }
}

// SIGTERM, exit 0 (the daemon flushes first), then everything the subscriber received, with the
// sequence numbers of every topic contiguous.
void stopAndTake(RunningDaemon& d, Received& r) {
  d.proc->signal(SIGTERM);
  ASSERT_EQ(d.proc->wait(30s), 0) << d.log();
  std::this_thread::sleep_for(300ms);
  r = d.sub->take();
  expectContiguousSequences(r);
}

// Runs `staff calibrate --frame sr2` on the stream's packets into `ref` and checks the SR2
// waveforms of `r` against it: every sample exactly once, indices contiguous from 0, equal to 1e-12
// relative.
void expectSr2EqualsStaffCalibrate(RunningDaemon& d, const Received& r,
                                   const pipeline::testing::StreamOut& stream,
                                   std::vector<CsvRow>& ref) {
  // The same input through staff calibrate.
  const std::string file = d.dir.file("stream.dwp");
  std::vector<std::uint8_t> bytes;
  for (const auto& p : stream.packets) bytes.insert(bytes.end(), p.begin(), p.end());
  transport::test::writeBytes(file, bytes);
  ChildProcess cal({kStaff, "calibrate", file, "--config", d.config, "--frame", "sr2", "--out",
                    d.dir.file("ref.csv"), "--quiet"},
                   d.dir.file("cal.out"), d.dir.file("cal.err"));
  ASSERT_EQ(cal.wait(120s), 0) << transport::test::readFile(d.dir.file("cal.err"));
  ref = readCsv(d.dir.file("ref.csv"));
  ASSERT_EQ(ref.size(), stream.samples);

  // SR2: every sample exactly once, indices contiguous from 0, equal to staff calibrate.
  const auto sr2 = parseAll<v1::WaveformBlock>(r.byTopic.at("staff.sc1.wf.sr2"));
  std::uint64_t next = 0;
  double worst = 0.0;
  for (const auto& b : sr2) {
    ASSERT_EQ(b.header().first_sample_index(), next);
    EXPECT_EQ(b.frame(), v1::SR2);
    EXPECT_FALSE(b.dc_included());
    EXPECT_EQ(b.header().mode(), v1::LIVE);
    EXPECT_LT(b.ByteSizeLong(), 65536u);
    for (int i = 0; i < b.bx_nt_size(); ++i) {
      const CsvRow& row = ref.at(next + static_cast<std::uint64_t>(i));
      EXPECT_EQ(b.tt2000_ns(i), row.t);
      EXPECT_EQ(b.quality(i), row.q) << next + i;
      const double v[3] = {b.bx_nt(i), b.by_nt(i), b.bz_nt(i)};
      for (int c = 0; c < 3; ++c) {
        if (std::isnan(row.b[c])) {
          EXPECT_TRUE(std::isnan(v[c]));
        } else {
          worst = std::max(worst, std::abs(v[c] - row.b[c]) / std::max(1.0, std::abs(row.b[c])));
        }
      }
    }
    next += static_cast<std::uint64_t>(b.bx_nt_size());
  }
  EXPECT_EQ(next, stream.samples);
  EXPECT_LE(worst, 1e-12);
  std::printf("SR2 samples published %llu, max relative difference to staff calibrate %.2e\n",
              static_cast<unsigned long long>(next), worst);
}

TEST(Staffd, PublishesEverySampleOnceAndEqualsStaffCalibrate) {
  const auto stream = testStream();
  RunningDaemon d;
  {
    Pusher push(d.in);
    for (const auto& p : stream.packets) push.send(p);
  }
  // Everything received but the kernel's last half window is published live; SIGTERM flushes the
  // rest (edge outputs) before exiting 0.
  ASSERT_TRUE(
      transport::test::waitFor([&] { return d.sub->count("staff.sc1.wf.sr2") > 200; }, 300s))
      << d.log();
  std::this_thread::sleep_for(1s);
  Received r;
  stopAndTake(d, r);
  if (HasFatalFailure()) return;

  std::vector<CsvRow> ref;
  expectSr2EqualsStaffCalibrate(d, r, stream, ref);
  if (HasFatalFailure()) return;

  // GSE: every sample with an attitude and a spin model, once; none before the attitude.
  const auto gse = parseAll<v1::WaveformBlock>(r.byTopic.at("staff.sc1.wf.gse"));
  std::uint64_t gseCount = 0, expectedGse = 0;
  for (const auto& row : ref)
    expectedGse += (row.q & (core::kAttitudeMissing | core::kNoSpinModel)) ? 0 : 1;
  std::uint64_t lastIndex = 0;
  bool first = true;
  for (const auto& b : gse) {
    EXPECT_TRUE(first || b.header().first_sample_index() >= lastIndex);
    for (int i = 0; i < b.quality_size(); ++i) EXPECT_FALSE(b.quality(i) & core::kAttitudeMissing);
    gseCount += static_cast<std::uint64_t>(b.bx_nt_size());
    lastIndex = b.header().first_sample_index() + static_cast<std::uint64_t>(b.bx_nt_size());
    first = false;
  }
  EXPECT_EQ(gseCount, expectedGse);
  EXPECT_LT(expectedGse, stream.samples);  // the first 20 s had no attitude

  // Events: the rate switches, the lost packet and the gap, the attitude.
  const auto events = parseAll<v1::Event>(r.byTopic.at("staff.sc1.event"));
  std::map<v1::EventKind, int> kinds;
  std::vector<std::string> startReasons;
  std::int64_t missing = 0;
  for (const auto& e : events) {
    kinds[e.kind()]++;
    if (e.kind() == v1::SEGMENT_START) startReasons.push_back(e.reason());
    if (e.kind() == v1::GAP && e.has_missing_samples()) missing += e.missing_samples();
  }
  EXPECT_EQ(startReasons,
            (std::vector<std::string>{"first", "sequence_jump", "rate_change", "rate_change"}));
  EXPECT_EQ(kinds[v1::SEGMENT_END], 4);
  EXPECT_EQ(kinds[v1::MODE_CHANGE], 2);
  EXPECT_EQ(kinds[v1::ATTITUDE_UPDATE], 1);
  EXPECT_EQ(kinds[v1::SPIN_MODEL_START], 1);
  EXPECT_EQ(missing, 25);  // the lost NBR packet (the rate-change gap has no countable samples)
  EXPECT_GT(r.byTopic.at("staff.sc1.dc.sr2").size(), 60u);
  EXPECT_GT(r.byTopic.at("staff.sc1.spectra.sr2").size(), 10u);
  // The last status says the input is done and counts what was sent.
  v1::Status last;
  ASSERT_TRUE(last.ParseFromString(r.byTopic.at("staff.status").back()));
  EXPECT_TRUE(last.input_done());
  EXPECT_EQ(last.messages_offered(), stream.packets.size());
  ASSERT_EQ(last.spacecraft_size(), 1);
  EXPECT_EQ(last.spacecraft(0).samples_decoded(), stream.samples);
  EXPECT_EQ(last.spacecraft(0).samples_published(), stream.samples);
}

// Packets at a real-time-like pace (40 ms apart, longer than the workers' idle delay before they
// prepare the next block): the live worker takes the prepared-block path, counted by
// staff_prepared_blocks_total, and the output still equals staff calibrate.
TEST(Staffd, PacedLivePacketsUsePreparedBlocksAndEqualStaffCalibrate) {
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kHbr, 30.0, 0.0}};
  spec.tones = {{Eigen::Vector3cd(cd(25, 0), cd(-10, 0), cd(5, 0)), 0.0},
                {Eigen::Vector3cd(cd(1, 0), cd(0, 1), cd(0.2, 0)), 3.0}};
  const auto stream =
      pipeline::testing::makeStream(spec, frames::FrameChain{frames::FrameChainConfig{}});
  RunningDaemon d;
  // Ready: the deconvolvers are built (packets sent before would wait in the input queue and then
  // be calibrated back to back, in full blocks).
  ASSERT_TRUE(transport::test::waitFor(
      [&] { return transport::test::httpGet(d.metricsPort, "/readyz").status == 200; }, 60s))
      << d.log();
  {
    Pusher push(d.in);
    for (const auto& p : stream.packets) {
      push.send(p);
      std::this_thread::sleep_for(40ms);
    }
  }
  // Everything but the kernel's last half window is out live, then the prepared-block count.
  ASSERT_TRUE(transport::test::waitFor(
      [&] { return d.sub->count("staff.sc1.wf.sr2") > 0 && d.sub->count("staff.status") > 0; },
      60s));
  std::this_thread::sleep_for(500ms);
  const std::string metrics = transport::test::httpGet(d.metricsPort, "/metrics").body;
  const std::string name = "staff_prepared_blocks_total{sc=\"1\"} ";
  const auto at = metrics.find(name);
  ASSERT_NE(at, std::string::npos) << metrics;
  // 30 one-second packets, the first ~10 filling the 9.1 s kernel: most of the others are prepared.
  const double prepared = std::stod(metrics.substr(at + name.size()));
  EXPECT_GE(prepared, 10.0) << d.log();
  std::printf("live blocks from prepared parts: %.0f\n", prepared);
  Received r;
  stopAndTake(d, r);
  if (HasFatalFailure()) return;
  std::vector<CsvRow> ref;
  expectSr2EqualsStaffCalibrate(d, r, stream, ref);
}

TEST(Staffd, SigtermMidStreamPublishesEverythingReceived) {
  const auto stream = testStream();
  RunningDaemon d(/*tcp=*/true);
  std::uint64_t sentSamples = 0;
  {
    Pusher push(d.in);
    const std::size_t half = stream.packets.size() / 2;
    for (std::size_t i = 0; i < half; ++i) {
      push.send(stream.packets[i]);
      const auto& p = stream.packets[i];
      if (p.size() > 18 && p[12] == 0x01)
        sentSamples += static_cast<std::uint64_t>((p[17] << 8) | p[18]);
    }
  }
  ASSERT_TRUE(transport::test::waitFor([&] { return d.sub->count("staff.sc1.wf.sr2") > 10; }, 120s))
      << d.log();
  std::this_thread::sleep_for(500ms);
  d.proc->signal(SIGTERM);
  ASSERT_EQ(d.proc->wait(30s), 0) << d.log();
  std::this_thread::sleep_for(300ms);
  const Received r = d.sub->take();
  std::uint64_t published = 0;
  for (const auto& b : parseAll<v1::WaveformBlock>(r.byTopic.at("staff.sc1.wf.sr2"))) {
    EXPECT_EQ(b.header().first_sample_index(), published);
    published += static_cast<std::uint64_t>(b.bx_nt_size());
  }
  EXPECT_EQ(published, sentSamples);
  EXPECT_NE(d.log().find("stopped cleanly"), std::string::npos) << d.log();
}

TEST(Staffd, RealPrometheusScrapesTheDaemonCounters) {
  constexpr const char* kPrometheus = "/usr/bin/prometheus";
  if (!std::filesystem::exists(kPrometheus))
    GTEST_SKIP() << "prometheus not installed: no real scrape tested";
  auto stream = testStream();
  // Three damaged packets: rejected for their CRC, counted.
  for (int i : {5, 40, 77}) stream.packets[static_cast<std::size_t>(i)][15] ^= 0x40;
  RunningDaemon d;
  std::uint64_t science = 0, pulses = 0;
  {
    Pusher push(d.in);
    for (std::size_t i = 0; i < stream.packets.size(); ++i) {
      push.send(stream.packets[i]);
      if (i == 5 || i == 40 || i == 77) continue;
      const auto kind = stream.packets[i][12];
      science += kind == 0x01;
      pulses += kind == 0x02;
    }
  }
  TempDir pdir;
  std::string cfg = transport::test::readFile(std::string(STAFF_SOURCE_DIR) +
                                              "/deploy/prometheus/prometheus.yml");
  const auto at = cfg.find("\"127.0.0.1:9464\"");
  ASSERT_NE(at, std::string::npos)
      << "the shipped config no longer names the target \"127.0.0.1:9464\"";
  cfg.replace(at, 16, "\"127.0.0.1:" + std::to_string(d.metricsPort) + "\"");
  const auto si = cfg.find("scrape_interval: 5s");
  if (si != std::string::npos) cfg.replace(si, 19, "scrape_interval: 1s");
  // Rule files are checked by their own test; this one only scrapes.
  std::string scrapeOnly;
  std::istringstream lines(cfg);
  bool inRules = false;
  for (std::string l; std::getline(lines, l);) {
    if (l.rfind("rule_files", 0) == 0) {
      inRules = true;
      continue;
    }
    if (inRules && (l.empty() || l[0] == ' ' || l[0] == '-')) continue;
    inRules = false;
    scrapeOnly += l + "\n";
  }
  std::ofstream(pdir.file("prometheus.yml")) << scrapeOnly;
  const std::uint16_t port = transport::test::freeLoopbackPort();
  ChildProcess prom({kPrometheus, "--config.file=" + pdir.file("prometheus.yml"),
                     "--storage.tsdb.path=" + pdir.file("tsdb"),
                     "--web.listen-address=127.0.0.1:" + std::to_string(port), "--log.level=warn"},
                    pdir.file("p.out"), pdir.file("p.err"));
  ASSERT_TRUE(transport::test::waitFor(
      [&] { return transport::test::httpGet(port, "/-/ready", 1000).status == 200; }, 30s))
      << transport::test::readFile(pdir.file("p.err"));
  auto value = [&](const std::string& promql) {
    const auto res =
        transport::test::httpGet(port, "/api/v1/query?query=" + transport::test::urlEncode(promql));
    const auto v = res.body.find("\"value\":[");
    if (res.status != 200 || v == std::string::npos) return std::string();
    const auto open = res.body.find(",\"", v);
    return res.body.substr(open + 2, res.body.find('"', open + 2) - open - 2);
  };
  auto waitValue = [&](const std::string& promql, const std::string& expected) {
    return transport::test::waitFor([&] { return value(promql) == expected; }, 40s);
  };
  EXPECT_TRUE(waitValue("up{job=\"staffd\"}", "1"))
      << transport::test::httpGet(port, "/api/v1/targets").body << "\n"
      << scrapeOnly;
  EXPECT_TRUE(
      waitValue("staff_packets_received_total{sc=\"1\",kind=\"science\"}", std::to_string(science)))
      << value("staff_packets_received_total{sc=\"1\",kind=\"science\"}");
  EXPECT_TRUE(waitValue("staff_packets_received_total{sc=\"1\",kind=\"sun_pulse\"}",
                        std::to_string(pulses)));
  // The damaged packets' APID is readable: they count for spacecraft 1.
  EXPECT_TRUE(waitValue("staff_packets_rejected_total{reason=\"crc\",sc=\"1\"}", "3"))
      << value("staff_packets_rejected_total{reason=\"crc\",sc=\"1\"}");
  // Segments and missing samples as the telemetry front end counts them on the same packets (a
  // damaged science packet is one more sequence jump).
  telemetry::TelemetryFrontEnd reference(telemetry::ApidMap::defaults());
  std::vector<telemetry::FrontEndItem> items;
  for (const auto& p : stream.packets) reference.push(p, items);
  reference.flush(items);
  EXPECT_TRUE(
      waitValue("staff_segments_total{sc=\"1\"}", std::to_string(reference.counters().segments)))
      << value("staff_segments_total{sc=\"1\"}");
  EXPECT_TRUE(waitValue("staff_missing_samples_total{sc=\"1\"}",
                        std::to_string(reference.counters().missingSamples)))
      << value("staff_missing_samples_total{sc=\"1\"}");
  EXPECT_TRUE(waitValue("staff_samples_decoded_total{sc=\"1\"}",
                        std::to_string(reference.counters().samples)));
  d.proc->signal(SIGTERM);
  EXPECT_EQ(d.proc->wait(30s), 0);
  prom.signal(SIGTERM);
  prom.wait(20s);
}

TEST(Staffd, CheckConfigPrintsTheEffectiveConfigurationAndRejectsBadFiles) {
  TempDir dir;
  const std::string good = writeConfig(dir, dir.ipc("in"), dir.ipc("out"), "127.0.0.1:0");
  ChildProcess ok({kStaffd, "--check-config", good}, dir.file("ok.out"), dir.file("ok.err"));
  ASSERT_EQ(ok.wait(30s), 0) << transport::test::readFile(dir.file("ok.err"));
  const std::string text = transport::test::readFile(dir.file("ok.out"));
  EXPECT_NE(text.find("nkern: 4096"), std::string::npos) << text;  // defaults filled in
  EXPECT_NE(text.find("block_seconds: 0.5"), std::string::npos) << text;
  const std::string tables = std::string("transfer_functions { directory: \"") + STAFF_SOURCE_DIR +
                             "/config/transfer-functions\" }\n";
  std::ofstream(dir.file("bad.textproto"))
      << "spacecraft { id: 1 }\ncalibration {\n  hbr { nshift: 0 }\n}\n"
      << tables;
  ChildProcess bad({kStaffd, "--check-config", dir.file("bad.textproto")}, dir.file("bad.out"),
                   dir.file("bad.err"));
  EXPECT_EQ(bad.wait(30s), 2);
  const std::string err = transport::test::readFile(dir.file("bad.err"));
  EXPECT_NE(err.find("bad.textproto:3:"), std::string::npos) << err;
  EXPECT_NE(err.find("nshift"), std::string::npos) << err;
  EXPECT_NE(err.find("fix:"), std::string::npos) << err;
  std::ofstream(dir.file("unknown.textproto")) << "spacecraft { id: 1 }\nnot_a_field: 3\n"
                                               << tables;
  ChildProcess unk({kStaffd, "--check-config", dir.file("unknown.textproto")}, dir.file("u.out"),
                   dir.file("u.err"));
  EXPECT_EQ(unk.wait(30s), 2);
  EXPECT_NE(transport::test::readFile(dir.file("u.err")).find("unknown.textproto:2:"),
            std::string::npos)
      << transport::test::readFile(dir.file("u.err"));
}

}  // namespace
}  // namespace staff
