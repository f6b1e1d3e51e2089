// Tests of frames/AttitudeHistory: piecewise-constant attitude (ICD 6), GSE view, bounded memory.
#include "frames/AttitudeHistory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "core/Error.hpp"
#include "frames/FrameChain.hpp"
#include "frames/GeiToGse.hpp"

namespace staff::frames {
namespace {

using core::Vec3;
namespace frame = core::frame;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr core::Tt2000Ns kSecond = core::kNsPerSecond;

// RA/Dec (deg, GEI J2000) of a GEI J2000 direction.
std::pair<double, double> raDec(const Eigen::Vector3d& v) {
  const Eigen::Vector3d u = v.normalized();
  return {std::atan2(u.y(), u.x()) / kDeg, std::asin(u.z()) / kDeg};
}

TEST(AttitudeHistory, UnitVectorFromRaDec) {
  EXPECT_LE((unitVectorFromRaDec(0, 0).v - Eigen::Vector3d::UnitX()).norm(), kEps);
  EXPECT_LE((unitVectorFromRaDec(90, 0).v - Eigen::Vector3d::UnitY()).norm(), kEps);
  EXPECT_LE((unitVectorFromRaDec(123, 90).v - Eigen::Vector3d::UnitZ()).norm(), kEps);
  EXPECT_LE((unitVectorFromRaDec(-90, 0).v + Eigen::Vector3d::UnitY()).norm(), kEps);
}

TEST(AttitudeHistory, NothingBeforeTheFirstAttitude) {
  AttitudeHistory h;
  EXPECT_FALSE(h.spinAxisGse(0).has_value());
  EXPECT_FALSE(h.sr2ToGse(0).has_value());
  h.add(100 * kSecond, 270.0, -64.0);
  EXPECT_FALSE(h.spinAxisGeiJ2000(100 * kSecond - 1).has_value());
  EXPECT_FALSE(h.sr2ToGse(100 * kSecond - 1).has_value());
  EXPECT_TRUE(h.sr2ToGse(100 * kSecond).has_value());
}

TEST(AttitudeHistory, PiecewiseConstantFromEachValidFromTime) {
  AttitudeHistory h;
  const core::Tt2000Ns t1 = 1000 * kSecond, t2 = 5000 * kSecond;
  EXPECT_EQ(h.add(t2, 10.0, -60.0), AttitudeVerdict::kAccepted);  // out of order on purpose
  EXPECT_EQ(h.add(t1, 250.0, -65.0), AttitudeVerdict::kAccepted);
  const auto a = unitVectorFromRaDec(250.0, -65.0).v, b = unitVectorFromRaDec(10.0, -60.0).v;
  EXPECT_EQ(h.spinAxisGeiJ2000(t1)->v, a);
  EXPECT_EQ(h.spinAxisGeiJ2000(t2 - 1)->v, a);
  EXPECT_EQ(h.spinAxisGeiJ2000(t2)->v, b);
  EXPECT_EQ(h.spinAxisGeiJ2000(t2 + 86400 * 365 * kSecond)->v, b);  // holds until the next one
  // The same valid-from time again replaces.
  EXPECT_EQ(h.add(t1, 251.0, -65.0), AttitudeVerdict::kAccepted);
  EXPECT_EQ(h.size(), 2u);
  EXPECT_EQ(h.spinAxisGeiJ2000(t1)->v, unitVectorFromRaDec(251.0, -65.0).v);
}

TEST(AttitudeHistory, InvalidAttitudesAreCountedAndDropped) {
  AttitudeHistory h;
  EXPECT_EQ(h.add(0, std::nan(""), 0.0), AttitudeVerdict::kInvalid);
  EXPECT_EQ(h.add(0, 0.0, 90.5), AttitudeVerdict::kInvalid);
  EXPECT_EQ(h.add(0, std::numeric_limits<double>::infinity(), 10.0), AttitudeVerdict::kInvalid);
  EXPECT_EQ(h.invalidCount(), 3u);
  EXPECT_EQ(h.size(), 0u);
  EXPECT_EQ(h.add(0, 0.0, -90.0), AttitudeVerdict::kAccepted);
}

TEST(AttitudeHistory, GseIsGeiToGseOfTheQueryTime) {
  const core::Tt2000Ns t = 20LL * 365 * 86400 * kSecond + 17 * kSecond;
  const auto truth = GeiToGse(t).geiJ2000ToGse() * unitVectorFromRaDec(93.0, -66.0);
  AttitudeHistoryConfig exactConfig;
  exactConfig.gseNodeSpacingS = 0.0;
  AttitudeHistory exact(exactConfig), interpolated;
  exact.add(0, 93.0, -66.0);
  interpolated.add(0, 93.0, -66.0);
  EXPECT_EQ(exact.spinAxisGse(t)->v, truth.v);
  // Interpolated between 60 s nodes: within GeiToGseInterpolator's 1e-12 rad.
  EXPECT_LE((interpolated.spinAxisGse(t)->v - truth.v).norm(), 1e-12);
  const auto m = interpolated.sr2ToGse(t);
  ASSERT_TRUE(m.has_value());
  EXPECT_LE((m->matrix().col(2) - interpolated.spinAxisGse(t)->v).norm(), 2 * kEps);
}

TEST(AttitudeHistory, SpinAxisAtTheEclipticPoleOfDateGivesSr2EqualGse) {
  // Pointing the spin axis at the ecliptic pole of date makes SR2 = GSE, and at the opposite pole
  // ISR2 = GSE (paper 5.8), to the rounding of the RA/Dec round trip.
  for (const char* text :
       {"2001-02-01T00:00:00Z", "2015-08-01T12:00:00Z", "2029-11-30T06:00:00Z"}) {
    const core::Tt2000Ns t = *core::parseUtcIso(text);
    const Eigen::Matrix3d gseToGei = GeiToGse(t).geiJ2000ToGse().matrix().transpose();
    AttitudeHistory north, south;
    const auto [raN, decN] = raDec(gseToGei * Eigen::Vector3d::UnitZ());
    const auto [raS, decS] = raDec(-gseToGei * Eigen::Vector3d::UnitZ());
    north.add(t, raN, decN);
    south.add(t, raS, decS);
    // A 1e-14 rad RA/Dec rounding turns X and Y by as much (far from the Sun line).
    const double tol = 1e-13;
    EXPECT_LE((north.sr2ToGse(t)->matrix() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
              tol)
        << text;
    const core::Transform<frame::Gse, frame::Isr2> isr2ToGse =
        *south.sr2ToGse(t) * FrameChain::isr2ToSr2();
    EXPECT_LE((isr2ToGse.matrix() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), tol)
        << text;
  }
}

TEST(AttitudeHistory, ClusterLikeAttitudeMakesIsr2CloseToGse) {
  // A spin axis fixed near the south ecliptic pole of J2000 (RA 90, Dec -66.56) drifts from the
  // pole of date only by precession (50 arcsec/yr): ISR2 stays within ~0.2 deg of GSE to 2010.
  AttitudeHistory h;
  h.add(0, 90.0, -66.5607);
  const core::Tt2000Ns t = *core::parseUtcIso("2010-01-01T00:00:00Z");
  const Eigen::Matrix3d m = (*h.sr2ToGse(t) * FrameChain::isr2ToSr2()).matrix();
  const double angle = std::acos(std::clamp(0.5 * (m.trace() - 1.0), -1.0, 1.0));
  EXPECT_LT(angle, 10 * 50.3 / 3600 * kDeg);  // ten years of general precession in longitude
  EXPECT_GT(angle, 0.0);
}

TEST(AttitudeHistory, MemoryIsBounded) {
  AttitudeHistoryConfig c;
  c.maxEntries = 100;
  AttitudeHistory h(c);
  for (int i = 0; i < 10000; ++i) h.add(i * 60 * kSecond, 0.01 * i, -60.0);
  EXPECT_EQ(h.size(), 100u);
  // The newest are kept; times before the oldest kept have no attitude any more (not invented).
  EXPECT_EQ(h.spinAxisGeiJ2000(9999 * 60 * kSecond)->v, unitVectorFromRaDec(0.01 * 9999, -60.0).v);
  EXPECT_EQ(h.spinAxisGeiJ2000(9900 * 60 * kSecond)->v, unitVectorFromRaDec(0.01 * 9900, -60.0).v);
  EXPECT_FALSE(h.spinAxisGeiJ2000(9900 * 60 * kSecond - 1).has_value());
}

TEST(AttitudeHistory, RejectsBadConfigs) {
  AttitudeHistoryConfig c;
  c.maxEntries = 0;
  EXPECT_THROW(AttitudeHistory{c}, core::ConfigError);
  c = AttitudeHistoryConfig{};
  c.gseNodeSpacingS = -1.0;
  EXPECT_THROW(AttitudeHistory{c}, core::ConfigError);
  c.gseNodeSpacingS = 7200.0;
  EXPECT_THROW(AttitudeHistory{c}, core::ConfigError);
}

}  // namespace
}  // namespace staff::frames
