// Tests of monitors/CrossCalibration and FgmToSr2 on synthetic inputs: ratio, relative difference
// and phase against the formulas of paper 9.3.1, every verdict of the selection, FGM arriving after
// STAFF, the running statistics, the frame chain's spin plane, configuration errors.
#include "monitors/CrossCalibration.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::monitors {
namespace {

constexpr core::Tt2000Ns kS = 1'000'000'000;
constexpr core::Tt2000Ns kT0 = 536500869184000000;  // 2017-01-01, a whole second
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kFgmPeriodS = 0.044643;

// The frames state: an attitude at kT0 - 1 h, sun pulses every 4 s, the paper's chain.
struct Frames {
  frames::AttitudeHistory attitude;
  frames::FrameChain chain{frames::FrameChainConfig{}};
  frames::SpinPhaseModel spin{frames::SpinPhaseModelConfig{}, 0.0};
  explicit Frames(const frames::FrameChainConfig& c = {}) : chain(c), spin({}, c.phi0Rad) {
    attitude.add(kT0 - 3600 * kS, 40.0, 55.0);
    for (int i = -10; i < 1000; ++i) spin.addPulse(kT0 + i * 4 * kS + 123'000'000, 4.0);
  }
  FrameInputs inputs() const { return {attitude, spin, chain}; }
  // A field given in SR2, as FGM would deliver it in GSE.
  FgmVector fgm(core::Tt2000Ns t, const Eigen::Vector3d& sr2) const {
    return {t, *attitude.sr2ToGse(t) * core::Vec3<core::frame::Sr2>(sr2)};
  }
};

std::vector<FgmVector> fgmRun(const Frames& f, core::Tt2000Ns from, core::Tt2000Ns to,
                              const Eigen::Vector3d& sr2) {
  std::vector<FgmVector> v;
  const core::Tt2000Ns p = static_cast<core::Tt2000Ns>(std::llround(kFgmPeriodS * 1e9));
  for (core::Tt2000Ns t = from; t < to; t += p) v.push_back(f.fgm(t, sr2));
  return v;
}

StaffDcEstimate staffFrom(core::Tt2000Ns t, const Eigen::Vector3d& fgmSr2, double gain,
                          double rotDeg) {
  const Eigen::Vector2d xy = gain * (Eigen::Rotation2Dd(rotDeg * kDeg) * fgmSr2.head<2>());
  return {t, xy.x(), xy.y(), 4.0, 0};
}

TEST(CrossCalibration, RatioRelativeDifferenceAndPhaseFollowPaper931) {
  Frames f;
  CrossCalibration xc({});
  const Eigen::Vector3d b(30.0, -40.0, 12.0);  // B_perp 50 nT
  xc.addFgm(fgmRun(f, kT0 - 5 * kS, kT0 + 20 * kS, b), kFgmPeriodS, f.inputs());
  std::vector<StaffDcEstimate> dc;
  for (int i = 0; i < 10; ++i) dc.push_back(staffFrom(kT0 + i * kS, b, 1.02, 3.0));
  std::vector<DcComparison> out(16);
  const auto r = xc.process(dc, out);
  ASSERT_EQ(r.written, 10u);
  EXPECT_EQ(r.pending, 0u);
  EXPECT_EQ(out[0].verdict, DcVerdict::kSpinUnstable);  // no previous period to compare with
  for (std::size_t i = 1; i < 10; ++i) {
    const DcComparison& d = out[i];
    ASSERT_EQ(d.verdict, DcVerdict::kSelected) << dcVerdictName(d.verdict);
    EXPECT_NEAR(d.fgmBPerpNt, 50.0, 1e-9);
    EXPECT_NEAR(d.ratio, 1.02, 1e-12);
    EXPECT_NEAR(d.relativeDifference, 0.02 / 1.01, 1e-12);
    EXPECT_NEAR(d.phaseDifferenceDeg, 3.0, 1e-9);
    EXPECT_NEAR(d.fgmPhaseDeg, std::atan2(-40.0, 30.0) / kDeg, 1e-9);
    EXPECT_TRUE(d.fgmVectors == 22 || d.fgmVectors == 23) << d.fgmVectors;  // 1 s at 22.4 Hz
  }
  const XcalStatistics s = xc.dcStatistics(0);
  EXPECT_EQ(s.windowS, 3600.0);
  EXPECT_EQ(s.ratio.count, 9u);
  EXPECT_NEAR(s.ratio.mean, 1.02, 1e-12);
  EXPECT_NEAR(s.phaseDeg.mean, 3.0, 1e-9);
  EXPECT_NEAR(s.ratio.sigma, 0.0, 1e-12);
}

// The phase difference wraps to (-180, 180]: STAFF at 179 deg and FGM at -179 deg differ by -2.
TEST(CrossCalibration, PhaseDifferenceWraps) {
  Frames f;
  CrossCalibration xc({});
  const Eigen::Vector3d b(-50.0 * std::cos(1 * kDeg), -50.0 * std::sin(1 * kDeg), 0.0);  // -179 deg
  xc.addFgm(fgmRun(f, kT0 - 2 * kS, kT0 + 5 * kS, b), kFgmPeriodS, f.inputs());
  std::vector<StaffDcEstimate> dc = {staffFrom(kT0, b, 1.0, -2.0),
                                     staffFrom(kT0 + kS, b, 1.0, -2.0)};
  std::vector<DcComparison> out(4);
  ASSERT_EQ(xc.process(dc, out).written, 2u);
  EXPECT_NEAR(out[1].phaseDifferenceDeg, -2.0, 1e-9);
  EXPECT_NEAR(out[1].staffPhaseDeg, 179.0, 1e-9);
}

// Every selection rule, each estimate under exactly one verdict; values still filled in.
TEST(CrossCalibration, SelectionVerdicts) {
  Frames f;
  CrossCalibrationConfig c;
  c.maxWaitS = 30.0;
  CrossCalibration xc(c);
  const Eigen::Vector3d b(20.0, 10.0, 5.0);
  auto fgm = fgmRun(f, kT0 - 2 * kS, kT0 + 12 * kS, b);
  // 4 s: one vector NaN; 5 s: half the vectors missing; after 12 s: none.
  for (auto& v : fgm) {
    if (v.time >= kT0 + 4 * kS && v.time < kT0 + 4 * kS + 60'000'000) v.b.v.x() = std::nan("");
  }
  std::erase_if(fgm, [](const FgmVector& v) {
    return v.time >= kT0 + 4 * kS + 500'000'000 && v.time < kT0 + 5 * kS + 500'000'000 &&
           (v.time / 1000) % 2 == 0;
  });
  xc.addFgm(fgm, kFgmPeriodS, f.inputs());
  std::vector<StaffDcEstimate> dc;
  for (int i = 0; i < 9; ++i) dc.push_back(staffFrom(kT0 + i * kS, b, 1.0, 0.0));
  dc[1].flags = core::kEdge;                            // staff flagged
  dc[3].spinPeriodS = 4.01;                             // period jump: 3 and 4 unstable
  const Eigen::Vector3d low(2.0, 1.0, 40.0);            // B_perp 2.2 nT
  dc[6] = staffFrom(kT0 + 6 * kS, low, 1.0, 0.0);       // STAFF low (FGM is not)
  dc.push_back(staffFrom(kT0 + 20 * kS, b, 1.0, 0.0));  // no FGM there
  dc.push_back(staffFrom(kT0 + 60 * kS, b, 1.0, 0.0));  // pushes 20 s past maxWait
  std::vector<DcComparison> out(16);
  const auto r = xc.process(dc, out);
  ASSERT_EQ(r.written, 10u);
  EXPECT_EQ(r.pending, 1u);  // 60 s waits for FGM
  const DcVerdict want[] = {DcVerdict::kSpinUnstable, DcVerdict::kStaffFlagged,
                            DcVerdict::kSelected,     DcVerdict::kSpinUnstable,
                            DcVerdict::kSpinUnstable, DcVerdict::kFgmSparse,
                            DcVerdict::kLowBPerp,     DcVerdict::kSelected,
                            DcVerdict::kSelected,     DcVerdict::kNoFgm};
  for (std::size_t i = 0; i < 10; ++i)
    EXPECT_EQ(out[i].verdict, want[i]) << i << " " << dcVerdictName(out[i].verdict);
  EXPECT_EQ(out[4].fgmVectors, 21);  // the NaN one left out; its verdict: spin first
  EXPECT_TRUE(std::isnan(out[9].ratio));
  EXPECT_NEAR(out[1].ratio, 1.0, 1e-12);  // computed although not selected
  EXPECT_EQ(xc.verdictCount(DcVerdict::kSelected), 3u);
  EXPECT_EQ(xc.verdictCount(DcVerdict::kSpinUnstable), 3u);
  EXPECT_EQ(xc.dcStatistics(0).ratio.count, 3u);
  // A NaN vector inside a window whose other rules pass: kFgmInvalid.
  CrossCalibration x2(c);
  x2.addFgm(fgm, kFgmPeriodS, f.inputs());
  std::vector<StaffDcEstimate> d2 = {staffFrom(kT0 + 3 * kS, b, 1.0, 0.0),
                                     staffFrom(kT0 + 4 * kS, b, 1.0, 0.0)};
  ASSERT_EQ(x2.process(d2, out).written, 2u);
  EXPECT_EQ(out[1].verdict, DcVerdict::kFgmInvalid);
  EXPECT_EQ(x2.fgmCounts().invalid, 1u);  // one vector (44.6 ms apart) within the 60 ms
}

// STAFF estimates that come before the FGM covering them wait, and are released when it comes;
// a full queue gives up its oldest (kDropped); the FGM buffer keeps only what can still be used.
TEST(CrossCalibration, EstimatesWaitForFgmAndTheQueueIsBounded) {
  Frames f;
  CrossCalibrationConfig c;
  c.pendingCapacity = 4;
  CrossCalibration xc(c);
  const Eigen::Vector3d b(20.0, 10.0, 5.0);
  std::vector<StaffDcEstimate> dc;
  for (int i = 0; i < 6; ++i) dc.push_back(staffFrom(kT0 + i * kS, b, 1.0, 0.0));
  std::vector<DcComparison> out(16);
  auto r = xc.process(dc, out);
  EXPECT_EQ(r.written, 0u);
  EXPECT_EQ(r.pending, 4u);
  EXPECT_EQ(xc.verdictCount(DcVerdict::kDropped), 2u);
  xc.addFgm(fgmRun(f, kT0, kT0 + 3 * kS + 400'000'000, b), kFgmPeriodS, f.inputs());
  r = xc.process({}, out);
  EXPECT_EQ(r.written, 1u);  // 2 s: FGM has reached 3.4 s, past 2.5 s; 3 s needs 3.5 s
  EXPECT_EQ(out[0].time, kT0 + 2 * kS);
  xc.addFgm(fgmRun(f, kT0 + 3 * kS + 400'000'000, kT0 + 10 * kS, b), kFgmPeriodS, f.inputs());
  r = xc.process({}, std::span(out).first(1));  // room for one: the other stays
  EXPECT_EQ(r.written, 1u);
  EXPECT_EQ(r.pending, 2u);
  r = xc.flush(out);
  EXPECT_EQ(r.written, 2u);
  EXPECT_EQ(out[1].time, kT0 + 5 * kS);
  // Out-of-order FGM is dropped and counted.
  xc.addFgm(fgmRun(f, kT0, kT0 + kS, b), kFgmPeriodS, f.inputs());
  EXPECT_GT(xc.fgmCounts().outOfOrder, 20u);
}

// FgmToSr2: with the paper's chain the spin plane is SR2 X-Y; with a tilted chain it is the DSS
// X-Y plane at the spin phase, exactly as the pipeline despins STAFF's DC field.
TEST(FgmToSr2, SpinPlaneOfThePipelinesChain) {
  Frames paper;
  const Eigen::Vector3d b(25.0, -35.0, 40.0);
  const FgmSr2 p = fgmToSr2(paper.fgm(kT0, b), paper.inputs());
  ASSERT_EQ(p.verdict, FgmVerdict::kOk);
  EXPECT_NEAR((p.b.v - b).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.spinPlane.v - Eigen::Vector3d(25.0, -35.0, 0.0)).norm(), 0.0, 1e-12);

  frames::FrameChainConfig tilted;
  tilted.bbsToSrs =
      Eigen::AngleAxisd(0.02, Eigen::Vector3d(1.0, 0.5, 0.0).normalized()).toRotationMatrix() *
      frames::defaultBbsToSrs();
  tilted.phi0Rad = 0.4;
  Frames t(tilted);
  ASSERT_FALSE(t.chain.isSimplified());
  const core::Tt2000Ns at = kT0 + 1'700'000'000;
  const FgmSr2 q = fgmToSr2(t.fgm(at, b), t.inputs());
  ASSERT_EQ(q.verdict, FgmVerdict::kOk);
  const Eigen::Matrix3d d = t.chain.dssToSr2(t.spin.evaluate(at).phiRad).matrix();
  Eigen::Vector3d dss = d.transpose() * b;
  dss.z() = 0.0;
  EXPECT_NEAR((q.spinPlane.v - d * dss).norm(), 0.0, 1e-12);
  EXPECT_GT(std::abs(q.spinPlane.z()), 0.1);  // the tilted spin plane is not SR2 X-Y

  // The Sun in SR2: in the X-Z plane on the +X side (ICD 9), unit.
  const auto sun = sunDirectionSr2(paper.attitude, kT0);
  ASSERT_TRUE(sun.has_value());
  EXPECT_NEAR(sun->y(), 0.0, 1e-12);
  EXPECT_GT(sun->x(), 0.0);
  EXPECT_NEAR(sun->norm(), 1.0, 1e-12);
  EXPECT_FALSE(sunDirectionSr2(frames::AttitudeHistory{}, kT0).has_value());

  // No attitude; no spin model on the general path; NaN.
  frames::AttitudeHistory none;
  frames::SpinPhaseModel noSpin({}, 0.0);
  EXPECT_EQ(fgmToSr2(paper.fgm(kT0, b), {none, paper.spin, paper.chain}).verdict,
            FgmVerdict::kNoAttitude);
  EXPECT_EQ(fgmToSr2(t.fgm(at, b), {t.attitude, noSpin, t.chain}).verdict,
            FgmVerdict::kNoSpinModel);
  EXPECT_EQ(fgmToSr2(paper.fgm(kT0, b), {paper.attitude, noSpin, paper.chain}).verdict,
            FgmVerdict::kOk);
  FgmVector nan = paper.fgm(kT0, b);
  nan.b.v.z() = std::nan("");
  EXPECT_EQ(fgmToSr2(nan, paper.inputs()).verdict, FgmVerdict::kInvalid);
}

TEST(CrossCalibration, InvalidConfigurationNamesTheField) {
  auto field = [](const CrossCalibrationConfig& c) {
    try {
      CrossCalibration x(c);
    } catch (const core::ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  CrossCalibrationConfig c;
  c.windowsS = {3600.0, 10.0};
  EXPECT_EQ(field(c), "monitors.xcal.windows_s[1]");
  c = {};
  c.maxWaitS = 0.5;
  EXPECT_EQ(field(c), "monitors.xcal.max_wait_s");
  c = {};
  c.waveform.bands = {{2.0, 1.0}};
  EXPECT_EQ(field(c), "monitors.xcal.waveform.bands[0]");
  c = {};
  c.minFgmCoverage = 0.0;
  EXPECT_EQ(field(c), "monitors.xcal.min_fgm_coverage");
  EXPECT_EQ(field(CrossCalibrationConfig{}), "accepted");
}

// A replay seek back (MonitorStage::seek, docs/science-monitors.md 6): the estimates waiting are
// decided with the FGM before the jump, then the FGM held is forgotten, so an estimate after the
// jump is compared with FGM after it only (here a field 100 s apart: another phase); the first
// estimate not later than those counted restarts the statistics, which then hold each estimate
// after the jump once. A seek forward keeps them.
TEST(CrossCalibration, SeekBackForgetsTheFgmAndRestartsTheStatistics) {
  Frames f;
  CrossCalibration xc({});
  const Eigen::Vector3d early(30.0, -40.0, 12.0), late(-40.0, 30.0, 12.0);
  std::vector<DcComparison> out(256);
  auto run = [&](core::Tt2000Ns from, int n, const Eigen::Vector3d& fgmField, double rotDeg) {
    xc.addFgm(fgmRun(f, from - 2 * kS, from + (n + 2) * kS, fgmField), kFgmPeriodS, f.inputs());
    std::vector<StaffDcEstimate> dc;
    for (int i = 0; i < n; ++i) dc.push_back(staffFrom(from + i * kS, fgmField, 1.0, rotDeg));
    return xc.process(dc, out).written;
  };
  // 100 s of the late field at 100..200 s, one estimate held back (FGM does not cover it yet).
  ASSERT_EQ(run(kT0 + 100 * kS, 100, late, 1.0), 100u);
  std::vector<StaffDcEstimate> held{staffFrom(kT0 + 205 * kS, late, 1.0, 1.0)};
  ASSERT_EQ(xc.process(held, out).written, 0u);
  EXPECT_EQ(xc.dcStatistics(0).ratio.count, 99u);
  // The seek: the held estimate decided with the FGM before the jump (it has none at 205 s).
  const auto fl = xc.flush(out);
  ASSERT_EQ(fl.written, 1u);
  EXPECT_EQ(out[0].verdict, DcVerdict::kNoFgm);
  xc.seek();
  EXPECT_EQ(xc.statisticsRestarts(), 0u);
  // Back to 0..50 s with the early field: FGM before the jump (the late field) is not used.
  const std::size_t n = run(kT0, 50, early, 2.0);
  ASSERT_EQ(n, 50u);
  std::size_t selected = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (out[i].verdict != DcVerdict::kSelected) continue;
    ++selected;
    EXPECT_NEAR(out[i].phaseDifferenceDeg, 2.0, 1e-9);
    EXPECT_NEAR(out[i].fgmBPerpNt, 50.0, 1e-9);
  }
  EXPECT_EQ(selected, 49u);  // the first: no spin period to compare with (forgotten)
  EXPECT_EQ(xc.statisticsRestarts(), 1u);
  const XcalStatistics s = xc.dcStatistics(0);
  EXPECT_EQ(s.ratio.count, 49u);  // not 99 + 49
  EXPECT_NEAR(s.phaseDeg.mean, 2.0, 1e-9);
  // A seek forward (to 400 s) keeps them.
  xc.flush(out);
  xc.seek();
  ASSERT_EQ(run(kT0 + 400 * kS, 20, early, 2.0), 20u);
  EXPECT_EQ(xc.statisticsRestarts(), 1u);
  EXPECT_EQ(xc.dcStatistics(0).ratio.count, 49u + 19u);
}

}  // namespace
}  // namespace staff::monitors
