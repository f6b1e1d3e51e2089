// Tests of `staff sim` as users run it (processes): the issue 6 acceptance (the shipped 1 Hz and
// 6 Hz scenarios through `staff calibrate` agree with the truth), the magnetopause crossing's
// ADC clipping and slew-limited flags, scenario errors with file:line and a fix, live output.
#include <gtest/gtest.h>
#include <zmq.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "CliTestSupport.hpp"
#include "core/QualityFlags.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/RawFileReader.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kDeg = 180.0 / std::numbers::pi;
const std::string kCli = STAFF_CLI;
const std::string kSource = STAFF_SOURCE_DIR;

using staff::testing::Csv;
using staff::testing::run;
using staff::testing::sinusoid;
using staff::testing::workDir;

struct Agreement {
  double amplitude = 0.0;  // worst |A_cal / A_truth - 1| over the three components
  double phaseDeg = 0.0;   // worst |phase_cal - phase_truth|
};

// Samples whose calibration the pipeline itself marks as not usable for a wave fit.
constexpr staff::core::QualityFlags kUnusable =
    staff::core::kEdge | staff::core::kNoSpinFit | staff::core::kSpinPhaseExtrapolated |
    staff::core::kNoSpinModel | staff::core::kAttitudeMissing;

// The calibrated frame against the truth without DC at the wave frequency, on the same samples.
Agreement compare(const Csv& cal, const Csv& truth,
                  const std::map<std::int64_t, std::size_t>& byTime, const std::string& frame,
                  double f, const std::string& scenario) {
  std::vector<double> t;
  std::array<std::vector<double>, 3> c, w;
  const std::int64_t t0 = cal.time.front();
  const char* axes[] = {"x", "y", "z"};
  for (std::size_t i = 0; i < cal.rows.size(); ++i) {
    const auto q = static_cast<staff::core::QualityFlags>(cal.at(i, "quality"));
    const auto it = byTime.find(cal.time[i]);
    if ((q & kUnusable) || it == byTime.end() || !std::isfinite(cal.at(i, "bx_nt"))) continue;
    t.push_back(static_cast<double>(cal.time[i] - t0) * 1e-9);
    for (int a = 0; a < 3; ++a) {
      c[a].push_back(cal.at(i, std::string("b") + axes[a] + "_nt"));
      w[a].push_back(truth.at(it->second, std::string("b") + axes[a] + "_" + frame + "_nodc_nt"));
    }
  }
  // A third: the `staff` preset's NBR fit span flags EDGE over 60.4 s at each end of a segment
  // (docs/calibration.md 9), which is 40 % of these 300 s NBR scenarios (37 % usable measured).
  EXPECT_GT(t.size(), cal.rows.size() / 3)
      << scenario << " " << frame << ": too few usable samples";
  Agreement g;
  for (int a = 0; a < 3; ++a) {
    const auto zc = sinusoid(t, c[a], f), zt = sinusoid(t, w[a], f);
    const double amp = std::abs(zc) / std::abs(zt) - 1.0, ph = std::arg(zc / zt) * kDeg;
    std::printf("%s %s %s: truth %.4f nT, amplitude error %+.4f%%, phase error %+.4f deg\n",
                scenario.c_str(), frame.c_str(), axes[a], std::abs(zt), 100.0 * amp, ph);
    g.amplitude = std::max(g.amplitude, std::abs(amp));
    g.phaseDeg = std::max(g.phaseDeg, std::abs(ph));
  }
  return g;
}

struct Shipped {
  const char* name;
  double waveHz;
};

// Issue 6 acceptance: the simulator's truth and `staff calibrate` agree on the shipped 1 Hz and
// 6 Hz scenarios within 0.5% amplitude and 0.5 deg phase in SR2 and GSE, B_perp within 0.2%.
// The scenarios keep their sensor noise, turbulence, second peaks, packet losses, sun-pulse
// drop-outs and jitter: the fits over ~250 s average them (docs/simulation.md).
TEST(SimAcceptance, ShippedWaveScenariosAgreeWithTheTruth) {
  for (const Shipped& sc :
       {Shipped{"wave_1hz_low_dc", 1.0}, Shipped{"wave_6hz_with_7p75hz", 6.0}}) {
    const fs::path d = workDir(sc.name);
    const std::string scenario = kSource + "/config/scenarios/" + sc.name + ".textproto";
    const std::string config = kSource + "/config/staffd.textproto";
    const fs::path dwp = d / "stream.dwp", truthCsv = d / "truth.csv";
    ASSERT_EQ(run(kCli + " sim " + scenario + " --out " + dwp.string() + " --truth " +
                      truthCsv.string() + " --quiet",
                  d / "sim.err"),
              0);
    for (const char* frame : {"sr2", "gse"}) {
      std::string cmd = kCli + " calibrate " + dwp.string() + " --config " + config + " --frame " +
                        frame + " --out " + (d / (std::string(frame) + ".csv")).string() +
                        " --quiet";
      if (std::string(frame) == "sr2") cmd += " --dc-out " + (d / "dc.csv").string();
      ASSERT_EQ(run(cmd, d / "calibrate.err"), 0) << cmd;
    }
    const Csv truth(truthCsv), sr2(d / "sr2.csv"), gse(d / "gse.csv"), dc(d / "dc.csv");
    std::map<std::int64_t, std::size_t> byTime;
    for (std::size_t i = 0; i < truth.rows.size(); ++i) byTime[truth.time[i]] = i;
    for (const auto& [frame, csv] :
         {std::pair<std::string, const Csv*>{"sr2", &sr2}, {"gse", &gse}}) {
      const Agreement g = compare(*csv, truth, byTime, frame, sc.waveHz, sc.name);
      EXPECT_LT(g.amplitude, 0.005) << sc.name << " " << frame;
      EXPECT_LT(g.phaseDeg, 0.5) << sc.name << " " << frame;
    }
    // The spin-plane DC field, sample by sample.
    double worst = 0.0, worstPhase = 0.0, mean = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < dc.rows.size(); ++i) {
      const auto q = static_cast<staff::core::QualityFlags>(sr2.at(i, "quality"));
      const auto it = byTime.find(dc.time[i]);
      if ((q & kUnusable) || it == byTime.end() || !std::isfinite(dc.at(i, "b_perp_nt"))) continue;
      const double e = dc.at(i, "b_perp_nt") / truth.at(it->second, "b_perp_nt") - 1.0;
      const double p =
          std::remainder(dc.at(i, "phase_deg") - truth.at(it->second, "dc_phase_deg"), 360.0);
      worst = std::max(worst, std::abs(e));
      worstPhase = std::max(worstPhase, std::abs(p));
      mean += e;
      ++n;
    }
    ASSERT_GT(n, dc.rows.size() / 3);  // the EDGE of the NBR fit span, as in compare()
    std::printf(
        "%s B_perp (%.2f nT): worst error %.4f%%, mean %+.4f%%, worst phase %.4f deg over %zu "
        "samples\n",
        sc.name, truth.at(0, "b_perp_nt"), 100.0 * worst, 100.0 * mean / static_cast<double>(n),
        worstPhase, n);
    EXPECT_LT(worst, 0.002) << sc.name;
    EXPECT_LT(worstPhase, 0.2) << sc.name;
  }
}

// The magnetopause scenario: the analogue output leaves the ADC range and the 12-bit deltas cannot
// follow within the reversal only, and what the ground decodes flags exactly what the truth says.
TEST(SimMagnetopause, ClippingAndSlewLimitedFlagsWhereExpected) {
  const fs::path d = workDir("magnetopause");
  const fs::path dwp = d / "stream.dwp", truthCsv = d / "truth.csv";
  ASSERT_EQ(
      run(kCli + " sim " + kSource + "/config/scenarios/magnetopause_crossing.textproto --out " +
              dwp.string() + " --truth " + truthCsv.string() + " --quiet",
          d / "sim.err"),
      0);
  const Csv truth(truthCsv);
  // Decode every science sample of the file; the truth's sent samples come in the same order.
  std::ifstream in(dwp, std::ios::binary);
  staff::telemetry::RawFileReader reader(in);
  staff::telemetry::PacketDecoder decoder(staff::telemetry::ApidMap::defaults());
  std::vector<staff::core::QualityFlags> decoded;
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  while (reader.next(packet, offset)) {
    const auto st = decoder.decode(packet);
    ASSERT_TRUE(st.ok);
    if (st.kind == staff::telemetry::PacketKind::kScience)
      decoded.insert(decoded.end(), decoder.science().flags.begin(), decoder.science().flags.end());
  }
  const double t0 = static_cast<double>(truth.time.front());
  const double reversalS = 150.0, reversalEndS = 150.12;
  std::size_t k = 0, slew = 0, clipped = 0, outside = 0;
  double firstFlag = 1e9, lastFlag = -1e9;
  for (std::size_t i = 0; i < truth.rows.size(); ++i) {
    const auto flags = static_cast<staff::core::QualityFlags>(truth.at(i, "flags"));
    const auto clip = static_cast<staff::core::QualityFlags>(truth.at(i, "clipped"));
    const double t = (static_cast<double>(truth.time[i]) - t0) * 1e-9;
    if (flags || clip) {
      firstFlag = std::min(firstFlag, t);
      lastFlag = std::max(lastFlag, t);
      // Within the reversal and the coils' response to it (the 0.3 Hz and 4 Hz corners: < 1 s).
      if (t < reversalS || t > reversalEndS + 1.0) ++outside;
    }
    slew += (flags & staff::core::kSlewLimited) ? 1 : 0;
    clipped += clip ? 1 : 0;
    if (truth.at(i, "sent") == 0.0) continue;
    ASSERT_LT(k, decoded.size());
    EXPECT_EQ(decoded[k], flags) << "sample at " << t << " s";
    ++k;
  }
  EXPECT_EQ(k, decoded.size());
  std::printf("magnetopause: %zu slew-limited and %zu clipped samples between %.2f and %.2f s\n",
              slew, clipped, firstFlag, lastFlag);
  EXPECT_GE(slew, 3u);
  EXPECT_GE(clipped, 1u);
  EXPECT_EQ(outside, 0u);
}

TEST(SimCommand, ScenarioErrorsNameFileLineAndFix) {
  const fs::path d = workDir("errors");
  const fs::path bad = d / "bad.textproto";
  std::ofstream(bad) << "spacecraft: 2\nstart_utc: \"2001-01-01T00:00:00Z\"\nduration_s: 60\nspin "
                        "{\n  period_s: 0.1\n}\n";
  std::string err;
  EXPECT_NE(
      run(kCli + " sim " + bad.string() + " --out " + (d / "x.dwp").string(), d / "err", &err), 0);
  EXPECT_NE(err.find("bad.textproto:5:"), std::string::npos) << err;
  EXPECT_NE(err.find("spin.period_s"), std::string::npos) << err;
  EXPECT_NE(err.find("fix:"), std::string::npos) << err;
  std::ofstream(bad) << "spacecraft: 2\nwaves { frequency: 3 }\n";
  EXPECT_NE(
      run(kCli + " sim " + bad.string() + " --out " + (d / "x.dwp").string(), d / "err", &err), 0);
  EXPECT_NE(err.find("bad.textproto:2:"), std::string::npos) << err;
}

// The shipped cross-calibration scenario: `staff sim` writes FGM packets (ICD 10), `staff decode`
// lists their vectors (--fgm-csv), and `staff monitors` recovers the planted FGM gain (1.5 %) and
// spin-phase (2 deg) errors from the file.
TEST(SimCommand, FgmPacketsThroughDecodeAndMonitors) {
  const fs::path d = workDir("fgm");
  const fs::path dwp = d / "xcal.dwp";
  std::string err;
  ASSERT_EQ(run(kCli + " sim " + kSource + "/config/scenarios/xcal_fgm_planted.textproto --out " +
                    dwp.string() + " --quiet",
                d / "sim.err", &err),
            0)
      << err;
  EXPECT_NE(err.find("\"fgm\":"), std::string::npos) << err;
  ASSERT_EQ(run(kCli + " decode " + dwp.string() + " --fgm-csv " + (d / "fgm.csv").string() +
                    " > " + (d / "science.csv").string(),
                d / "decode.err", &err),
            0)
      << err;
  // 900 s at 44643 us: 20160 vectors in 917 packets of 22 (the last shorter), none rejected.
  EXPECT_NE(err.find("\"fgm\":917"), std::string::npos) << err;
  EXPECT_NE(err.find("\"fgm_vectors\":20160"), std::string::npos) << err;
  EXPECT_NE(err.find("\"rejected_total\":0"), std::string::npos) << err;
  const Csv fgm(d / "fgm.csv");
  ASSERT_EQ(fgm.rows.size(), 20160u);
  for (std::size_t i = 1; i < fgm.rows.size(); ++i)
    ASSERT_NEAR(fgm.at(i, "tt2000_ns") - fgm.at(i - 1, "tt2000_ns"), 44'643'000.0, 16'000.0) << i;
  const double b = std::hypot(fgm.at(0, "bx_nt"), fgm.at(0, "by_nt"), fgm.at(0, "bz_nt"));
  EXPECT_NEAR(b, 1.015 * std::sqrt(45.0 * 45 + 40 * 40 + 20 * 20), 2.6);  // B0 + waves (2.5 nT)
  EXPECT_EQ(fgm.at(0, "valid"), 1.0);

  const fs::path summary = d / "monitors.json";
  ASSERT_EQ(run(kCli + " monitors " + dwp.string() + " --config " + kSource +
                    "/config/staffd.textproto --dc-csv " + (d / "dc.csv").string() + " > " +
                    summary.string(),
                d / "monitors.err", &err),
            0)
      << err;
  std::ifstream in(summary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string json = ss.str();
  auto number = [&](const std::string& after, const std::string& key) {
    const auto at = json.find("\"" + key + "\":", json.find(after));
    EXPECT_NE(at, std::string::npos) << key << " in " << json;
    return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
  };
  std::printf("%s\n", json.c_str());
  EXPECT_EQ(number("", "fgm_vectors"), 20160.0);
  // 900 s of 1 s estimates less the EDGE of the `staff` preset's NBR fit span (60.4 s at each end,
  // docs/calibration.md 9): 779 selected (859 before the span).
  EXPECT_GT(number("\"window_0\"", "ratio_count"), 700.0);
  EXPECT_NEAR(number("\"window_0\"", "ratio_mean") * 1.015, 1.0, 1e-3);
  EXPECT_NEAR(number("\"window_0\"", "phase_mean_deg"), -2.0, 0.1);
  const Csv dc(d / "dc.csv");
  EXPECT_GT(dc.rows.size(), 850u);
}

// Live: the packets pushed to a PULL socket are the file's packets, in the same order.
TEST(SimCommand, LiveOutputIsTheFileStream) {
  const fs::path d = workDir("live");
  const std::string scenario = kSource + "/config/scenarios/quiet_lobe.textproto";
  ASSERT_EQ(run(kCli + " sim " + scenario + " --out " + (d / "file.dwp").string() + " --quiet",
                d / "file.err"),
            0);
  void* ctx = zmq_ctx_new();
  void* pull = zmq_socket(ctx, ZMQ_PULL);
  const int hwm = 100000;
  zmq_setsockopt(pull, ZMQ_RCVHWM, &hwm, sizeof hwm);
  const std::string endpoint = "ipc://" + (d / "in.ipc").string();
  ASSERT_EQ(zmq_bind(pull, endpoint.c_str()), 0);
  std::string err;
  ASSERT_EQ(run(kCli + " sim " + scenario + " --to " + endpoint + " --speed max --quiet",
                d / "live.err", &err),
            0)
      << err;
  EXPECT_NE(err.find("\"sun_pulse\":"), std::string::npos) << err;
  std::ifstream in(d / "file.dwp", std::ios::binary);
  staff::telemetry::RawFileReader reader(in);
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0, n = 0;
  std::vector<std::uint8_t> buf(70000);
  while (reader.next(packet, offset)) {
    zmq_pollitem_t item{pull, 0, ZMQ_POLLIN, 0};
    ASSERT_EQ(zmq_poll(&item, 1, 5000), 1) << "packet " << n << " not received";
    const int size = zmq_recv(pull, buf.data(), buf.size(), 0);
    ASSERT_EQ(size, static_cast<int>(packet.size()));
    EXPECT_TRUE(std::equal(packet.begin(), packet.end(), buf.begin())) << "packet " << n;
    ++n;
  }
  EXPECT_GT(n, 700u);
  zmq_close(pull);
  zmq_ctx_term(ctx);
}

}  // namespace
