// The science monitors in the live daemon (issue 18; docs/science-monitors.md): a `staff sim`
// stream with FGM packets that read 1.5 % high and are turned by 2 deg, and a right-hand circular
// wave at theta_kB 30 deg, sent to a live staffd by `staff replay`: the staff.sc1.xcal messages
// carry the planted ratio and phase (as `staff monitors` finds them on the same file), the metrics
// follow the messages, the staff.sc1.waves messages the wave's polarisation, staff.sc1.noise the
// noise intervals; with monitors switched off, none of the three topics is published.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "StaffdClients.hpp"
#include "core/Time.hpp"
#include "reliability/DaemonHarness.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;

constexpr const char* kStaff = STAFF_CLI;

// Spacecraft 1, NBR, 5 minutes: a 64 nT field; a right-hand circular wave at 2 Hz,
// theta_kB 30 deg; FGM at 22.4 Hz, 1.5 % high on every axis and turned by +2 deg about the spin
// axis.
constexpr const char* kScenario = R"(name: "monitors_daemon_test"
spacecraft: 1
rate: NBR
duration_s: 300
start_utc: "2001-02-24T21:00:00Z"
seed: 7
attitude { ra_deg: 35.0 dec_deg: 62.0 packet_interval_s: 60 }
dc_field { level_gse_nt { x: 45 y: -40 z: 20 } }
waves { name: "rh" frequency_hz: 2.0 amplitude_nt: 0.5 polarisation: RIGHT theta_kb_deg: 30 phi_deg: 40 }
fgm {
  noise_rms_nt { x: 0.01 y: 0.01 z: 0.01 }
  gain_error { x: 0.015 y: 0.015 z: 0.015 }
  spin_phase_error_deg: 2.0
}
)";

// The number after "key": in a JSON text, from position `from`.
double jsonNumber(const std::string& text, const std::string& key, std::size_t from = 0) {
  const auto at = text.find("\"" + key + "\":", from);
  if (at == std::string::npos) return std::nan("");
  return std::stod(text.substr(at + key.size() + 3));
}

struct LiveRun {
  std::vector<v1::CrossCalibration> xcal;
  std::vector<v1::WavePolarisation> waves;
  std::vector<v1::NoiseFloor> noise;
  std::string metrics;             // scraped once the xcal messages stopped coming, before the stop
  std::size_t xcalBeforeStop = 0;  // xcal messages received when the metrics were scraped
};

// A live staffd on `config`, the file sent by `staff replay --speed max`; metrics scraped once
// the monitors' messages have stopped coming; then SIGTERM (the flush publishes the rest).
LiveRun runLive(const TempDir& dir, const std::string& config, const std::string& in,
                const std::string& out, const std::string& file) {
  LiveRun r;
  ChildProcess d({reliability::kStaffd, "--config", config}, dir.file("d.out"), dir.file("d.err"));
  reliability::Subscriber sub(out);
  std::uint16_t port = 0;
  EXPECT_TRUE(waitFor(
      [&] {
        port = reliability::loggedMetricsPort(transport::test::readFile(dir.file("d.err")));
        return port != 0 && transport::test::httpGet(port, "/readyz", 1000).status == 200;
      },
      60s))
      << transport::test::readFile(dir.file("d.err"));
  EXPECT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 30s));
  ChildProcess replay({kStaff, "replay", file, "--to", in, "--speed", "max", "--quiet"},
                      dir.file("r.out"), dir.file("r.err"));
  EXPECT_EQ(replay.wait(120s), 0) << transport::test::readFile(dir.file("r.err"));
  // Everything sent is through once the published counts stay put for a second.
  auto settle = [&] {
    std::size_t last = SIZE_MAX;
    waitFor(
        [&] {
          std::this_thread::sleep_for(1s);
          const std::size_t n = sub.total() - sub.count("staff.status");
          const bool still = n == last;
          last = n;
          return still && n > 0;
        },
        60s);
  };
  settle();
  r.metrics = transport::test::httpGet(port, "/metrics").body;
  r.xcalBeforeStop = sub.count("staff.sc1.xcal");
  ::kill(d.pid(), SIGTERM);
  EXPECT_EQ(d.wait(60s), 0) << transport::test::readFile(dir.file("d.err"));
  settle();  // the stop's flush (live: no input_done status to wait for)
  for (const auto& [topic, payloads] : sub.take()) {
    if (topic == "staff.sc1.xcal")
      for (auto& m : test::parseAll<v1::CrossCalibration>(payloads)) r.xcal.push_back(m);
    if (topic == "staff.sc1.waves")
      for (auto& m : test::parseAll<v1::WavePolarisation>(payloads)) r.waves.push_back(m);
    if (topic == "staff.sc1.noise")
      for (auto& m : test::parseAll<v1::NoiseFloor>(payloads)) r.noise.push_back(m);
  }
  return r;
}

TEST(StaffdMonitors, PlantedGainErrorAndWavePolarisationOnTheTopicsAndMetrics) {
  TempDir dir;
  const std::string in = dir.ipc("in"), out = dir.ipc("out");
  const std::string config = reliability::writeConfig(dir, in, out, "send_high_water_mark: 0");
  std::ofstream(dir.file("scenario.textproto")) << kScenario;
  const std::string file = dir.file("s.dwp");
  ChildProcess sim({kStaff, "sim", dir.file("scenario.textproto"), "--out", file},
                   dir.file("sim.out"), dir.file("sim.err"));
  ASSERT_EQ(sim.wait(120s), 0) << transport::test::readFile(dir.file("sim.err"));

  // The batch reference on the same file, with the same configuration.
  ChildProcess mon({kStaff, "monitors", file, "--config", config}, dir.file("mon.out"),
                   dir.file("mon.err"));
  ASSERT_EQ(mon.wait(120s), 0) << transport::test::readFile(dir.file("mon.err"));
  const std::string json = transport::test::readFile(dir.file("mon.out"));
  const auto w0 = json.find("\"window_0\"");
  ASSERT_NE(w0, std::string::npos) << json;
  const double batchRatio = jsonNumber(json, "ratio_mean", w0);
  const double batchPhase = jsonNumber(json, "phase_mean_deg", w0);
  const double batchCount = jsonNumber(json, "ratio_count", w0);
  ASSERT_GT(batchCount, 200) << json;

  const LiveRun r = runLive(dir, config, in, out, file);
  ASSERT_FALSE(r.xcal.empty()) << transport::test::readFile(dir.file("d.err"));

  // Every DC estimate exactly once, in time order, with a verdict; the selected ones' ratio.
  std::int64_t lastT = INT64_MIN;
  std::size_t estimates = 0, selected = 0;
  for (std::size_t i = 0; i < r.xcal.size(); ++i) {
    const auto& m = r.xcal[i];
    EXPECT_EQ(m.header().sequence(), i);
    EXPECT_EQ(m.header().spacecraft(), 1u);
    ASSERT_EQ(m.dc_statistics_size(), 2);  // 1 h, 24 h
    EXPECT_EQ(m.dc_statistics(0).window_s(), 3600.0);
    for (const auto& e : m.dc()) {
      EXPECT_GT(e.tt2000_ns(), lastT);
      lastT = e.tt2000_ns();
      ++estimates;
      EXPECT_NE(e.verdict(), v1::XCAL_VERDICT_UNSPECIFIED);
      if (e.verdict() == v1::XCAL_SELECTED) {
        ++selected;
        EXPECT_NEAR(e.ratio(), 1.0 / 1.015, 0.01);
      }
    }
  }
  const auto& final = r.xcal.back().dc_statistics(0);
  // The planted error recovered (1 / 1.015 = 0.98522, -2 deg; STAFF's own DC field is 0.04 % low
  // against the truth, docs/science-monitors.md), and the live daemon agrees with the batch tool.
  EXPECT_NEAR(final.ratio_mean(), 1.0 / 1.015, 1e-3);
  EXPECT_NEAR(final.phase_mean_deg(), -2.0, 0.1);
  EXPECT_EQ(static_cast<double>(final.ratio_count()), batchCount);
  EXPECT_NEAR(final.ratio_mean(), batchRatio, 1e-9);
  EXPECT_NEAR(final.phase_mean_deg(), batchPhase, 1e-7);
  EXPECT_EQ(final.ratio_count(), selected);
  std::printf(
      "xcal: %zu messages, %zu estimates, %zu selected; 1 h ratio %.6f (batch %.6f), phase %.4f "
      "deg\n",
      r.xcal.size(), estimates, selected, final.ratio_mean(), batchRatio, final.phase_mean_deg());

  // The metrics, scraped before the stop, hold what the last message before the scrape said.
  const double metricRatio =
      reliability::scrapeSum(r.metrics, "staff_xcal_bperp_ratio", "sc=\"1\",window=\"1h\"");
  const double metricPhase = reliability::scrapeSum(r.metrics, "staff_xcal_phase_deviation_degrees",
                                                    "sc=\"1\",window=\"1h\"");
  EXPECT_NEAR(metricRatio, 1.0 / 1.015, 1e-3) << r.metrics;
  EXPECT_NEAR(metricPhase, -2.0, 0.1);
  EXPECT_GT(
      reliability::scrapeSum(r.metrics, "staff_xcal_dc_estimates_total", "verdict=\"selected\""),
      200.0);
  EXPECT_GT(reliability::scrapeSum(r.metrics, "staff_waves_cells_total", "sc=\"1\""), 0.0);
  EXPECT_GT(reliability::scrapeSum(r.metrics, "staff_noise_intervals_total", "sc=\"1\""), 0.0);

  // Waves: at the wave's bin, right-handed, circular, theta_kB 30 deg, planar.
  ASSERT_FALSE(r.waves.empty());
  std::size_t atWave = 0;
  for (const auto& m : r.waves) {
    EXPECT_EQ(m.psd_trace_nt2_per_hz_size(), 129);  // nfft 256
    EXPECT_DOUBLE_EQ(m.bin_hz(), 25.0 / 256.0);
    if (!m.have_b0()) continue;
    for (int i = 0; i < m.bin_size(); ++i) {
      if (std::abs(m.frequency_hz(i) - 2.0) > 0.5 * m.bin_hz()) continue;
      ++atWave;
      EXPECT_EQ(m.sense(i), v1::RIGHT_HANDED);
      EXPECT_GE(m.ellipticity(i), 0.95);
      EXPECT_GE(m.planarity(i), 0.9);
      EXPECT_NEAR(m.theta_kb_deg(i), 30.0, 2.0);
    }
  }
  EXPECT_GT(atWave, 3u);

  // Noise: intervals of the NBR bands, judged against the curve.
  ASSERT_FALSE(r.noise.empty());
  EXPECT_EQ(r.noise.front().bands_size(), 5);
  EXPECT_EQ(r.noise.front().header().rate(), v1::NBR);
}

TEST(StaffdMonitors, SwitchedOffPublishesNoMonitorTopicAndRejectsBadSettingsByName) {
  TempDir dir;
  const std::string in = dir.ipc("in"), out = dir.ipc("out");
  std::string config = reliability::writeConfig(dir, in, out);
  const std::string base = transport::test::readFile(config);
  std::ofstream(config, std::ios::app)
      << "monitors { xcal { enabled: false } waves { enabled: false } noise { enabled: false } }\n";
  const std::string file = dir.file("s.dwp");
  std::string shortScenario = kScenario;
  shortScenario.replace(shortScenario.find("duration_s: 300"), 15, "duration_s: 60");
  std::ofstream(dir.file("scenario.textproto")) << shortScenario;
  ChildProcess sim({kStaff, "sim", dir.file("scenario.textproto"), "--out", file},
                   dir.file("sim.out"), dir.file("sim.err"));
  ASSERT_EQ(sim.wait(120s), 0) << transport::test::readFile(dir.file("sim.err"));
  const LiveRun r = runLive(dir, config, in, out, file);
  EXPECT_TRUE(r.xcal.empty());
  EXPECT_TRUE(r.waves.empty());
  EXPECT_TRUE(r.noise.empty());

  // A bad setting fails at the start naming the field.
  const std::string bad = dir.file("bad.textproto");
  std::ofstream(bad) << base << "monitors { waves { nfft: 7 } }\n";
  ChildProcess check({reliability::kStaffd, "--check-config", bad}, dir.file("c.out"),
                     dir.file("c.err"));
  EXPECT_NE(check.wait(60s), 0);
  EXPECT_NE(transport::test::readFile(dir.file("c.err")).find("monitors.waves.nfft"),
            std::string::npos)
      << transport::test::readFile(dir.file("c.err"));
}

// Issue 18 (replay seek): the monitors see only the pipeline's output, so at a seek
// (`staff control seek`, docs/operations.md) they must start afresh with it. A real staffd
// --replay of a 5 min stream whose field turns by 0.2 deg/s (an estimate compared with FGM from
// across the jump would be degrees off), sought back by 100 s once the statistics hold estimates
// past the target: after the seek the DC estimates start again at the target (none left out
// because the stream went back), every selected one has its own FGM (the planted ratio and phase
// to the spin fit's precision), the statistics restart (logged) and hold exactly the selected
// estimates after the seek, each time once: none counted twice.
TEST(StaffdMonitors, ReplaySeekBackStartsTheMonitorsAfreshWithoutCountingTwice) {
  TempDir dir;
  const std::string out = dir.ipc("out"), control = dir.ipc("ctl");
  const std::string config = dir.file("staffd.textproto");
  std::ofstream(config) << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                        << "/config/transfer-functions\" }\n"
                        << "calibration { preset: \"caa\" }\n"
                        << "spacecraft { id: 1 }\n"
                        << "output { endpoint: \"" << out
                        << "\" status_interval_s: 0.2 send_high_water_mark: 0 }\n";
  std::string scenario = kScenario;
  const std::string level = "dc_field { level_gse_nt { x: 45 y: -40 z: 20 } }";
  scenario.replace(scenario.find(level), level.size(),
                   "dc_field { level_gse_nt { x: 45 y: -40 z: 20 } rotation_rate_deg_per_s: 0.2 "
                   "rotation_axis_gse { x: 0.2 y: 0.4 z: 1.0 } }");
  std::ofstream(dir.file("scenario.textproto")) << scenario;
  const std::string file = dir.file("s.dwp");
  ChildProcess sim({kStaff, "sim", dir.file("scenario.textproto"), "--out", file},
                   dir.file("sim.out"), dir.file("sim.err"));
  ASSERT_EQ(sim.wait(120s), 0) << transport::test::readFile(dir.file("sim.err"));
  const std::int64_t t0 = *core::parseUtcIso("2001-02-24T21:00:00Z");
  constexpr std::int64_t kS = core::kNsPerSecond;

  ChildProcess d({reliability::kStaffd, "--replay", file, "--speed", "10", "--config", config,
                  "--no-metrics", "--control", control},
                 dir.file("d.out"), dir.file("d.err"));
  test::CollectingSub sub(out);
  auto xcal = [&] { return test::parseAll<v1::CrossCalibration>(sub.payloads("staff.sc1.xcal")); };
  auto latestSelected = [&] {
    std::int64_t t = INT64_MIN;
    for (const auto& m : xcal())
      for (const auto& e : m.dc())
        if (e.verdict() == v1::XCAL_SELECTED) t = std::max(t, e.tt2000_ns());
    return t;
  };
  // Seek back to 60 s once estimates up to 160 s are counted.
  ASSERT_TRUE(waitFor([&] { return latestSelected() > t0 + 160 * kS; }, 90s))
      << transport::test::readFile(dir.file("d.err"));
  const std::int64_t target = t0 + 60 * kS;
  auto control_ = [&](const std::vector<std::string>& args, const std::string& name) {
    std::vector<std::string> argv{kStaff, "control", control};
    argv.insert(argv.end(), args.begin(), args.end());
    ChildProcess c(argv, dir.file(name + ".out"), dir.file(name + ".err"));
    return c.wait(30s).value_or(-1);
  };
  ASSERT_EQ(control_({"seek", std::to_string(target)}, "seek"), 0)
      << transport::test::readFile(dir.file("seek.err"));
  ASSERT_EQ(control_({"speed", "max"}, "speed"), 0);
  ASSERT_EQ(d.wait(60s), 0) << transport::test::readFile(dir.file("d.err"));
  std::this_thread::sleep_for(300ms);
  sub.stop();

  // The jump: the first estimate earlier than one before it.
  const auto msgs = xcal();
  ASSERT_FALSE(msgs.empty());
  std::vector<v1::XcalDcEstimate> before, after;
  std::int64_t last = INT64_MIN;
  std::size_t seekMessage = 0;
  for (std::size_t i = 0; i < msgs.size(); ++i)
    for (const auto& e : msgs[i].dc()) {
      if (after.empty() && e.tt2000_ns() < last) seekMessage = i;
      (after.empty() && e.tt2000_ns() >= last ? before : after).push_back(e);
      if (after.empty()) last = e.tt2000_ns();
    }
  ASSERT_FALSE(after.empty()) << "no estimate went back in time: the seek was not seen";
  // After the seek, the estimates start again at the target (once the spin model is back: a DC
  // field needs it) and go on in time order.
  EXPECT_GE(after.front().tt2000_ns(), target);
  EXPECT_LT(after.front().tt2000_ns(), target + 20 * kS);
  std::set<std::int64_t> times;
  double sum = 0.0;
  std::size_t selected = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    const auto& e = after[i];
    EXPECT_TRUE(times.insert(e.tt2000_ns()).second) << "estimate at " << e.tt2000_ns() << " twice";
    if (i > 0) {
      EXPECT_GT(e.tt2000_ns(), after[i - 1].tt2000_ns());
    }
    if (e.verdict() != v1::XCAL_SELECTED) continue;
    ++selected;
    sum += e.ratio();
    // Its own FGM, not FGM from before the jump (100 s of this field: 20 deg). The ratio: STAFF's
    // own DC field is 0.35 % low with the field turning this fast (docs/science-monitors.md 8).
    EXPECT_NEAR(e.ratio(), 1.0 / 1.015, 1e-2) << "at " << (e.tt2000_ns() - t0) / kS << " s";
    EXPECT_NEAR(e.phase_difference_deg(), -2.0, 0.3) << "at " << (e.tt2000_ns() - t0) / kS << " s";
  }
  // Nothing left out by going back: about the stream's 300 - 60 s of estimates after the seek.
  EXPECT_GT(after.size(), 200u);
  EXPECT_GT(selected, 150u);
  // The statistics restarted: they hold exactly the selected estimates after the seek.
  const auto& final = msgs.back().dc_statistics(0);
  EXPECT_EQ(final.ratio_count(), selected);
  EXPECT_NEAR(final.ratio_mean(), sum / static_cast<double>(selected), 1e-9);
  // And the message at the seek still carried the statistics before it (nothing lost before).
  EXPECT_GT(msgs[seekMessage > 0 ? seekMessage - 1 : 0].dc_statistics(0).ratio_count(), 50u);
  EXPECT_NE(transport::test::readFile(dir.file("d.err")).find("xcal_statistics_restart"),
            std::string::npos);
  std::printf("seek: %zu estimates before, %zu after (%zu selected), final 1 h count %llu\n",
              before.size(), after.size(), selected,
              static_cast<unsigned long long>(final.ratio_count()));
}

}  // namespace
}  // namespace staff
