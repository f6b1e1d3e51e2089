// The whole chain on `staff sim` streams whose FGM packets (ICD 10) the simulator itself makes from
// its truth with planted errors: forward model -> packets -> telemetry front end -> spacecraft
// pipeline -> MonitorStage (issue 18 item 2). The 1 h cross-calibration statistics recover a
// planted FGM gain error of 1.5 % and spin-phase error of 2 deg, find none when none is planted,
// and the SVD polarisation of a right-hand wave with B0 from the FGM packets is right (theta_kB
// following a turning field as the truth does); the noise monitor finds planted lines and not the
// waves' quantisation products.
#include "monitors/MonitorStage.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "pipeline/PipelineTestSupport.hpp"
#include "simulation/StreamSimulator.hpp"

namespace staff::monitors {
namespace {

struct StageRun {
  MonitorStageOutput out;
  MonitorStageCounts counts;
  XcalStatistics hour, day;
  telemetry::FrontEndCounters frontEnd;
  std::uint64_t selected = 0;
};

StageRun runStage(const simulation::ScenarioSpec& spec, const MonitorStageConfig& cfg = {}) {
  simulation::StreamSimulator sim(spec);
  telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
  pipeline::PipelineConfig pc;
  pc.spacecraft = spec.spacecraft;
  pipeline::SpacecraftPipeline p(pc, pipeline::testing::calibrationsFor(spec.spacecraft));
  MonitorStage stage(cfg);
  StageRun run;
  pipeline::PipelineOutput po;
  std::vector<telemetry::FrontEndItem> items;
  auto feed = [&] {
    for (const auto& it : items) {
      stage.push(it, p);
      p.push(it, po);
    }
    items.clear();
    stage.process(po, p, run.out);
    po.clear();
  };
  simulation::SimBatch batch;
  while (sim.next(batch)) {
    for (const simulation::SimPacket& pk : batch.packets)
      if (!pk.lost) {
        fe.push(pk.bytes, items);
        feed();
      }
    batch.clear();
  }
  fe.flush(items);
  feed();
  p.flush(po);
  stage.process(po, p, run.out);
  stage.flush(run.out);
  run.counts = stage.counts();
  run.hour = stage.xcal().dcStatistics(0);
  run.day = stage.xcal().dcStatistics(1);
  run.frontEnd = fe.counters();
  run.selected = stage.xcal().verdictCount(DcVerdict::kSelected);
  return run;
}

// The cross-calibration scenario of MonitorStreams_test (B_perp 40-80 nT turning through every
// phase in the hour, waves at 1 and 6 Hz for the bands), with the simulator's FGM at 22.4 Hz.
simulation::ScenarioSpec xcalScenario(double durationS) {
  simulation::ScenarioSpec s;
  s.spacecraft = 2;
  s.durationS = durationS;
  s.start = *core::parseUtcIso("2001-02-24T21:00:00Z");
  s.seed = 24;
  s.attitude.raDeg = 35.0;
  s.attitude.decDeg = 62.0;
  s.dcField.levelGseNt = {45.0, -40.0, 20.0};
  s.dcField.rotationRateDegPerS = 0.03;
  s.dcField.rotationAxisGse = {0.2, 0.4, 1.0};
  simulation::WaveSpec w1;
  w1.frequencyHz = 1.0;
  w1.amplitudeNt = 2.0;
  w1.thetaKbDeg = 60.0;
  w1.oscillationAngleDeg = 30.0;
  s.waves.push_back(w1);
  simulation::WaveSpec w6 = w1;
  w6.frequencyHz = 6.0;
  w6.amplitudeNt = 0.5;
  w6.phiDeg = 120.0;
  s.waves.push_back(w6);
  s.fgm.enabled = true;
  s.fgm.noiseRmsNt = {0.01, 0.01, 0.01};
  return s;
}

// Hours of the runs: 1 by default; STAFF_XCAL_HOURS sets more.
double hours() {
  const char* v = std::getenv("STAFF_XCAL_HOURS");
  const double h = v ? std::atof(v) : 1.0;
  return h > 0.0 ? h : 1.0;
}

void print(const char* name, const StageRun& r) {
  std::printf(
      "%s: %zu DC comparisons, %llu selected; 1 h ratio %.6f sigma %.2e n %llu, phase %+.4f deg "
      "sigma %.4f; 24 h ratio %.6f sigma %.2e n %llu, phase %+.4f deg; %zu band comparisons; FGM "
      "%llu packets %llu vectors\n",
      name, r.out.dc.size(), static_cast<unsigned long long>(r.selected), r.hour.ratio.mean,
      r.hour.ratio.sigma, static_cast<unsigned long long>(r.hour.ratio.count), r.hour.phaseDeg.mean,
      r.hour.phaseDeg.sigma, r.day.ratio.mean, r.day.ratio.sigma,
      static_cast<unsigned long long>(r.day.ratio.count), r.day.phaseDeg.mean, r.out.bands.size(),
      static_cast<unsigned long long>(r.counts.fgmPackets),
      static_cast<unsigned long long>(r.counts.fgmVectors));
}

// Issue 18: "a planted 1.5 % gain error and 2 deg phase error between FGM and STAFF are recovered
// by the 1 h statistics within 0.1 % and 0.1 deg". FGM reads 1.015 x the field turned by +2 deg
// about the spin axis: STAFF / FGM = 1 / 1.015, STAFF - FGM = -2 deg.
TEST(MonitorStage, SimulatedFgmGainAndPhaseErrorAreRecovered) {
  auto spec = xcalScenario(hours() * 3600.0);
  spec.fgm.gainError = {0.015, 0.015, 0.015};
  spec.fgm.spinPhaseErrorDeg = 2.0;
  const StageRun r = runStage(spec);
  print("planted", r);
  EXPECT_EQ(r.frontEnd.rejectedTotal(), 0u);
  EXPECT_EQ(r.counts.fgmVectors, r.frontEnd.fgmVectors);
  ASSERT_GT(r.hour.ratio.count, 3300u);
  EXPECT_NEAR(r.hour.ratio.mean * 1.015, 1.0, 1e-3);
  EXPECT_NEAR(r.hour.phaseDeg.mean, -2.0, 0.1);
  EXPECT_GT(r.out.bands.size(), 100u);
}

// "With no planted error the 24 h mean ratio is 1 within 0.05 %": the whole run's statistics, the
// 1 h window by default, the 24 h one with STAFF_XCAL_HOURS=24 (docs/science-monitors.md 8).
TEST(MonitorStage, SimulatedFgmWithoutErrorGivesRatioOne) {
  const double h = hours();
  const StageRun r = runStage(xcalScenario(h * 3600.0));
  print("none", r);
  const XcalStatistics& s = h >= 24.0 ? r.day : r.hour;
  ASSERT_GT(s.ratio.count, static_cast<std::uint64_t>(3300 * std::min(h, 24.0)));
  EXPECT_NEAR(s.ratio.mean, 1.0, 5e-4);
  EXPECT_NEAR(s.phaseDeg.mean, 0.0, 0.05);
}

// The polarisation tests' stream: 240 s on spacecraft 3, B0 (30, 25, -40) nT GSE; the waves are
// the test's own.
simulation::ScenarioSpec polarisationScenario() {
  simulation::ScenarioSpec s;
  s.spacecraft = 3;
  s.durationS = 240.0;
  s.start = *core::parseUtcIso("2007-03-26T07:20:00Z");
  s.seed = 8;
  s.attitude.raDeg = 80.0;
  s.attitude.decDeg = -60.0;
  s.dcField.levelGseNt = {30.0, 25.0, -40.0};
  return s;
}

// A right-hand circularly polarised 2 Hz wave at theta_kB = 30 deg, B0 from the FGM packets.
TEST(MonitorStage, PolarisationWithB0FromTheFgmPackets) {
  simulation::ScenarioSpec s = polarisationScenario();
  simulation::WaveSpec w;
  w.frequencyHz = 2.0;
  w.amplitudeNt = 0.3;
  w.polarisation = simulation::Polarisation::kRight;
  w.thetaKbDeg = 30.0;
  w.phiDeg = 40.0;
  s.waves.push_back(w);
  s.fgm.enabled = true;
  const StageRun r = runStage(s);
  ASSERT_GE(r.out.cells.size(), 3u);
  for (const PolarisationCell& c : r.out.cells) {
    ASSERT_TRUE(c.haveB0);
    std::size_t k = static_cast<std::size_t>(std::lround(2.0 / c.binHz));
    for (std::size_t j : {k - 1, k + 1})
      if (c.bins[j].psdTraceNt2PerHz > c.bins[k].psdTraceNt2PerHz) k = j;
    const WaveParameters& p = c.bins[k];
    std::printf("cell %lld: %.3f Hz ellipticity %+.4f %s planarity %.4f theta %.2f phi %.2f\n",
                static_cast<long long>(c.start), p.frequencyHz, p.ellipticity,
                polarisationSenseName(p.sense), p.planarity, p.thetaKbDeg, p.phiDeg);
    ASSERT_TRUE(p.analysed);
    EXPECT_GE(p.ellipticity, 0.95);
    EXPECT_EQ(p.sense, PolarisationSense::kRight);
    EXPECT_NEAR(p.thetaKbDeg, 30.0, 2.0);
    EXPECT_GE(p.planarity, 0.9);
    EXPECT_NEAR(std::remainder(p.phiDeg - 40.0, 360.0), 0.0, 2.0);
  }
  EXPECT_EQ(r.counts.cellsWithoutB0, 0u);
}

// Issue 18 (noticed): theta_kB "drifts" when the background field turns. The simulated wave's k is
// fixed in GSE from B0 at the wave's start (docs/simulation.md), so as B0 turns the true angle
// between k and B0 changes: physics of the stream, not of the monitor. With B0 turning by 0.1
// deg/s (24 deg in the 4 min), each cell's theta_kB follows the true angle between that k and the
// field at the cell's middle within 0.5 deg, while the true angle itself moves away from the 30
// deg set at the start by several degrees (so the test can tell the two apart).
TEST(MonitorStage, ThetaKbFollowsTheTurningFieldAsTheTruthDoes) {
  simulation::ScenarioSpec s = polarisationScenario();
  s.dcField.rotationRateDegPerS = 0.1;
  s.dcField.rotationAxisGse = {0.3, -0.5, 0.2};
  simulation::WaveSpec w;
  w.frequencyHz = 2.0;
  w.amplitudeNt = 0.3;
  w.polarisation = simulation::Polarisation::kRight;
  w.thetaKbDeg = 30.0;
  w.phiDeg = 40.0;
  s.waves.push_back(w);
  s.fgm.enabled = true;
  // The truth: k from B0 at t = 0 (the scenario's rule), B0(t) turned about the axis.
  constexpr double kRad = std::numbers::pi / 180.0;
  const Eigen::Vector3d level = s.dcField.levelGseNt, axis = s.dcField.rotationAxisGse.normalized();
  const Eigen::Vector3d b0 = level.normalized();
  const Eigen::Vector3d u = (Eigen::Vector3d::UnitX() - b0.x() * b0).normalized(), v = b0.cross(u);
  const Eigen::Vector3d k =
      std::cos(30.0 * kRad) * b0 +
      std::sin(30.0 * kRad) * (std::cos(40.0 * kRad) * u + std::sin(40.0 * kRad) * v);
  auto trueThetaDeg = [&](double tS) {
    const Eigen::Vector3d b = Eigen::AngleAxisd(0.1 * kRad * tS, axis) * level;
    return std::acos(std::abs(k.dot(b.normalized()))) / kRad;
  };
  const StageRun r = runStage(s);
  ASSERT_GE(r.out.cells.size(), 3u);
  double largestMove = 0.0;
  for (const PolarisationCell& c : r.out.cells) {
    ASSERT_TRUE(c.haveB0);
    std::size_t j = static_cast<std::size_t>(std::lround(2.0 / c.binHz));
    for (std::size_t q : {j - 1, j + 1})
      if (c.bins[q].psdTraceNt2PerHz > c.bins[j].psdTraceNt2PerHz) j = q;
    const WaveParameters& p = c.bins[j];
    ASSERT_TRUE(p.analysed);
    const double mid = 0.5e-9 * static_cast<double>(c.start + c.end - 2 * s.start);
    const double truth = trueThetaDeg(mid);
    std::printf("cell at %.0f s: theta_kB %.3f, true %.3f (set 30 at 0 s)\n", mid, p.thetaKbDeg,
                truth);
    EXPECT_NEAR(p.thetaKbDeg, truth, 0.5) << "cell at " << mid << " s";
    EXPECT_EQ(p.sense, PolarisationSense::kRight);
    largestMove = std::max(largestMove, std::abs(truth - 30.0));
  }
  EXPECT_GT(largestMove, 3.0);  // the truth itself moved: the drift is the field's
}

// The noise monitor in the stage, on HBR streams: a 50 Hz line of 10 pT (power-line
// interference) is found at 50 Hz in every interval it is on, and nothing in the same stream
// without it; with every monitor switched off the stage produces nothing at all.
simulation::ScenarioSpec hbrScenario() {
  simulation::ScenarioSpec s;
  s.spacecraft = 1;
  s.rate = core::BitRate::kHbr;
  s.durationS = 150.0;
  s.start = *core::parseUtcIso("2004-05-01T10:00:00Z");
  s.seed = 3;
  s.attitude.raDeg = 60.0;
  s.attitude.decDeg = -55.0;
  s.dcField.levelGseNt = {20.0, 15.0, -10.0};
  return s;
}

// Every full noise interval of `run` (the last, partial one aside) reports a line within `tolHz`
// of `hz`; prints each line found (its ratios to the median and to the sensitivity curve).
void expectLineInEveryFullInterval(const StageRun& run, double hz, double tolHz) {
  for (const NoiseResult& n : run.out.noise) {
    if (n.segments < 10) continue;  // the last, partial interval
    bool found = false;
    for (const SpectralLine& l : n.lines) {
      std::printf("interval %lld: line at %.3f Hz, %.0f x the median, %.0f x the curve\n",
                  static_cast<long long>(n.start), l.frequencyHz, l.peakRatio, l.curveRatio);
      found = found || std::abs(l.frequencyHz - hz) < tolHz;
    }
    EXPECT_TRUE(found) << "no " << hz << " Hz line in the interval at " << n.start;
  }
}

TEST(MonitorStage, NoiseMonitorFindsAPlantedFiftyHertzLineAndNothingWithoutIt) {
  const StageRun clean = runStage(hbrScenario());
  ASSERT_GE(clean.out.noise.size(), 2u);
  for (const NoiseResult& n : clean.out.noise) {
    EXPECT_EQ(n.rate, core::BitRate::kHbr);
    EXPECT_FALSE(n.anyFlag()) << "clean interval at " << n.start << " flagged";
  }
  auto spec = hbrScenario();
  simulation::WaveSpec line;
  line.frequencyHz = 50.0;
  line.amplitudeNt = 0.01;
  spec.waves.push_back(line);
  const StageRun r = runStage(spec);
  ASSERT_EQ(r.out.noise.size(), clean.out.noise.size());
  expectLineInEveryFullInterval(r, 50.0, 0.5);
  EXPECT_GT(r.counts.noiseLines, 0u);
  EXPECT_EQ(clean.counts.noiseLines, 0u);

  MonitorStageConfig off;
  off.xcalEnabled = off.wavesEnabled = off.noiseEnabled = false;
  const StageRun none = runStage(spec, off);
  EXPECT_TRUE(none.out.empty());
  EXPECT_EQ(none.counts.noiseIntervals, 0u);
}

// Issue 18 (noticed): with the 1 Hz and 6 Hz waves of the cross-calibration scenario the line
// detector reported weak "lines" at 4, 5, 8 and 11 Hz (Z). They are the waves' harmonics and
// intermodulation products, aliased at 25 Hz, made by the 16-bit ADC's quantisation (the
// simulated analogue noise is below one step there, so nothing dithers it: with 10x the sensor
// noise they are gone, with raw 16-bit telemetry instead of delta compression they are the same,
// without the waves there is none), 10-18x their neighbours on a floor 0.1-0.3x the sensitivity
// curve, so 0.4-4.3x the curve. A line must now stand above the curve by the threshold too: none
// is reported on that stream (the detector without the curve's part still finds them: the test's
// stream has them), while a planted 10 pT line at 8.5 Hz is found in every interval.
TEST(MonitorStage, NoiseLinesNotReportedForTheWavesQuantisationProductsButAPlantedOneIs) {
  const auto spec = xcalScenario(300.0);
  MonitorStageConfig medianOnly;
  medianOnly.noiseNbr.lineAboveCurve = false;
  const StageRun before = runStage(spec, medianOnly);
  std::size_t products = 0;
  for (const NoiseResult& n : before.out.noise) products += n.lines.size();
  EXPECT_GT(products, 0u) << "the stream no longer has the products: the test shows nothing";

  const StageRun r = runStage(spec);
  ASSERT_GE(r.out.noise.size(), 4u);
  for (const NoiseResult& n : r.out.noise)
    for (const SpectralLine& l : n.lines)
      ADD_FAILURE() << "interval " << n.start << ": line at " << l.frequencyHz << " Hz, "
                    << l.peakRatio << " x the median, " << l.curveRatio << " x the curve";
  EXPECT_EQ(r.counts.noiseLines, 0u);

  auto planted = spec;
  simulation::WaveSpec line;
  line.frequencyHz = 8.5;
  line.amplitudeNt = 0.01;
  planted.waves.push_back(line);
  const StageRun p = runStage(planted);
  ASSERT_EQ(p.out.noise.size(), r.out.noise.size());
  expectLineInEveryFullInterval(p, 8.5, 0.15);
}

}  // namespace
}  // namespace staff::monitors
