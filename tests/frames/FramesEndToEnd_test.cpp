// End to end through staff_frames: a field known in GSE, spun into sensor vectors by the true
// geometry, comes back in SR2, ISR2 and GSE through the spin phase model, the chain and attitude.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "frames/AttitudeHistory.hpp"
#include "frames/FrameChain.hpp"
#include "frames/GeiToGse.hpp"
#include "frames/SpinPhaseModel.hpp"

namespace staff::frames {
namespace {

using core::Vec3;
namespace frame = core::frame;

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr core::Tt2000Ns kSecond = core::kNsPerSecond;

// The bound: with a transfer function of 1 nothing but rounding separates the recovered
// field from the truth; 1e-9 relative leaves room for the ~1e-15 that rounding costs.
constexpr double kRelativeTolerance = 1e-9;

FrameChainConfig misalignedConfig() {
  std::mt19937_64 rng(2014);
  std::uniform_real_distribution<double> u(-0.5 * kDeg, 0.5 * kDeg);
  auto tilt = [&] {
    return Eigen::Matrix3d(Eigen::AngleAxisd(u(rng), Eigen::Vector3d::UnitX()) *
                           Eigen::AngleAxisd(u(rng), Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(u(rng), Eigen::Vector3d::UnitZ()));
  };
  FrameChainConfig c;
  c.scsToOss(0, 1) = 0.0035;  // 0.2 deg non-orthogonality (paper 3.1)
  c.scsToOss(2, 0) = -0.002;
  c.ossToDss = tilt() * c.ossToDss;
  c.dssToBbs = tilt() * c.dssToBbs;
  c.bbsToSrs = tilt() * c.bbsToSrs;
  c.phi0Rad = 0.4;
  return c;
}

// The field in GSE: a DC field and a 6 Hz wave, elliptically polarised about an oblique k.
Eigen::Vector3d fieldGse(double t) {
  const Eigen::Vector3d dc(3.0, -12.0, 25.0);
  const Eigen::Vector3d k = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  const Eigen::Vector3d e1 = k.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d e2 = k.cross(e1);
  const double w = kTwoPi * 6.0 * t;
  return dc + 2.0 * std::cos(w) * e1 + 1.2 * std::sin(w) * e2;
}

void runEndToEnd(const FrameChainConfig& config) {
  const core::Tt2000Ns base = *core::parseUtcIso("2004-08-12T11:00:00Z");
  const core::SampleClock clock(base, 450);  // HBR
  const std::int64_t samples = 450 * 60;

  // Spin: 4 s exactly, pulses from 20 s before to 80 s after, two missing (bridged).
  const double periodS = 4.0;
  const core::Tt2000Ns firstPulse = base - 20 * kSecond + 700'000'000;
  SpinPhaseModel spin({}, config.phi0Rad);
  for (int p = 0; p < 25; ++p) {
    if (p == 9 || p == 10) continue;
    ASSERT_EQ(spin.addPulse(firstPulse + p * 4 * kSecond, periodS), PulseVerdict::kAccepted);
  }
  // Attitude: valid from an hour before, changed by a manoeuvre half-way through.
  AttitudeHistory attitude;
  const core::Tt2000Ns manoeuvre = base + 30 * kSecond;
  attitude.add(base - 3600 * kSecond, 95.0, -64.0);
  attitude.add(manoeuvre, 96.0, -63.5);
  const FrameChain chain(config);
  const Eigen::Matrix3d scsToDss = config.ossToDss * config.scsToOss;
  const Eigen::Matrix3d dssToSrs = config.bbsToSrs * config.dssToBbs;

  double worstSr2 = 0.0, worstGse = 0.0;
  for (std::int64_t k = 0; k < samples; ++k) {
    const core::Tt2000Ns t = clock.timeNs(k);
    const double seconds = clock.secondsFrom(base, k);
    const Eigen::Vector3d b = fieldGse(seconds);

    // Forward, from the geometry of ICD 9 in words: SR2 Z the spin axis, X towards the Sun in
    // the plane of Z and the Earth-Sun line (Gram-Schmidt), Y = Z x X; SRS X at azimuth phi.
    const double ra = t < manoeuvre ? 95.0 : 96.0, dec = t < manoeuvre ? -64.0 : -63.5;
    const Eigen::Vector3d z =
        (GeiToGse(t).geiJ2000ToGse() * unitVectorFromRaDec(ra, dec)).v.normalized();
    const Eigen::Vector3d x = (Eigen::Vector3d::UnitX() - z.x() * z).normalized();
    const Eigen::Vector3d y = z.cross(x);
    const double phi = config.phi0Rad + kTwoPi * clock.secondsFrom(firstPulse, k) / periodS;
    const Eigen::Vector3d srsX = std::cos(phi) * x + std::sin(phi) * y;
    const Eigen::Vector3d srsY = -std::sin(phi) * x + std::cos(phi) * y;
    const Eigen::Vector3d bSrs(b.dot(srsX), b.dot(srsY), b.dot(z));
    const Eigen::Vector3d bDss = dssToSrs.transpose() * bSrs;
    const Vec3<frame::Scs> bScs(scsToDss.partialPivLu().solve(bDss));
    const Eigen::Vector3d trueSr2(b.dot(x), b.dot(y), b.dot(z));

    // Back, through the library.
    const SpinPhase phase = spin.evaluate(clock, k);
    ASSERT_EQ(phase.flags, 0u) << k;
    const Vec3<frame::Sr2> sr2 = chain.scsToSr2(phase.phiRad) * bScs;
    const Vec3<frame::Isr2> isr2 = FrameChain::sr2ToIsr2() * sr2;
    const auto toGse = attitude.sr2ToGse(t);
    ASSERT_TRUE(toGse.has_value()) << k;
    const Vec3<frame::Gse> gse = *toGse * sr2;

    const double norm = b.norm();
    worstSr2 = std::max(worstSr2, (sr2.v - trueSr2).norm() / norm);
    worstGse = std::max(worstGse, (gse.v - b).norm() / norm);
    ASSERT_LE((isr2.v - Eigen::Vector3d(trueSr2.x(), -trueSr2.y(), -trueSr2.z())).norm(),
              kRelativeTolerance * norm);
  }
  std::printf("  worst relative error: SR2 %.2e, GSE %.2e (%s path)\n", worstSr2, worstGse,
              chain.isSimplified() ? "simplified" : "general");
  EXPECT_LE(worstSr2, kRelativeTolerance);
  EXPECT_LE(worstGse, kRelativeTolerance);
}

TEST(FramesEndToEnd, FieldKnownInGseComesBackWithDefaultMatrices) {
  runEndToEnd(FrameChainConfig{});
}

TEST(FramesEndToEnd, FieldKnownInGseComesBackThroughMisalignedChain) {
  const FrameChainConfig c = misalignedConfig();
  ASSERT_FALSE(FrameChain(c).isSimplified());
  runEndToEnd(c);
}

TEST(FramesEndToEnd, NoGseBeforeTheFirstAttitudeAndNoSr2BeforeTheFirstPulse) {
  // What the calibration publishes at the start of a stream: samples before any attitude get
  // kAttitudeMissing and no GSE; samples before any pulse get kNoSpinModel and no SR2.
  const core::Tt2000Ns base = *core::parseUtcIso("2004-08-12T11:00:00Z");
  AttitudeHistory attitude;
  attitude.add(base + 10 * kSecond, 95.0, -64.0);
  EXPECT_FALSE(attitude.sr2ToGse(base + 10 * kSecond - 1).has_value());
  EXPECT_TRUE(attitude.sr2ToGse(base + 10 * kSecond).has_value());
  const SpinPhaseModel spin({}, 0.0);
  EXPECT_EQ(spin.evaluate(core::SampleClock(base, 25), 0).flags, core::kNoSpinModel);
}

}  // namespace
}  // namespace staff::frames
