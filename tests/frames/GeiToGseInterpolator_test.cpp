// Tests of frames/GeiToGseInterpolator: the fast path against GeiToGse, its slow reference.
#include "frames/GeiToGseInterpolator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "frames/GeiToGse.hpp"

namespace staff::frames {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr core::Tt2000Ns kSecond = core::kNsPerSecond;

double angleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  // Rotation angle of a b^T from its antisymmetric part (accurate for tiny angles, unlike acos).
  const Eigen::Matrix3d r = a * b.transpose();
  const Eigen::Vector3d w(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  return std::asin(std::min(1.0, 0.5 * w.norm()));
}

// Departure of the true rotation from the geodesic between nodes: wdot * spacing^2 / 8, wdot the
// largest change of the rotation rate: 2 e n w = 1.37e-15 rad/s^2 from the orbit's eccentricity
// (e = 0.0167, n = w = 2e-7 rad/s) plus 0.21e-15 from the Earth's monthly 4670 km loop about the
// Earth-Moon barycentre; with 60 s nodes 7.1e-13 rad. Rounding adds a few eps.
constexpr double kInterpolationBoundRad = 1.58e-15 * 60.0 * 60.0 / 8.0 + 16 * kEps;

TEST(GeiToGseInterpolator, MatchesGeiToGseWithinTheInterpolationBound) {
  std::mt19937_64 rng(60);
  const core::Tt2000Ns y2000 = *core::parseUtcIso("2000-01-01T00:00:00Z");
  const core::Tt2000Ns y2030 = *core::parseUtcIso("2030-12-31T00:00:00Z");
  std::uniform_int_distribution<core::Tt2000Ns> start(y2000, y2030);
  GeiToGseInterpolator fast;
  double worst = 0.0;
  for (int run = 0; run < 40; ++run) {
    // A stream: 10 minutes of times 2.2 ms apart, sampled every 0.7 s here.
    const core::Tt2000Ns t0 = start(rng);
    for (core::Tt2000Ns t = t0; t < t0 + 600 * kSecond; t += 700'000'000 + 2'222'222) {
      const Eigen::Matrix3d m = fast.at(t).matrix();
      worst = std::max(worst, angleBetween(m, GeiToGse(t).geiJ2000ToGse().matrix()));
      ASSERT_TRUE(fast.at(t).isProperRotation(8 * kEps));
    }
  }
  std::printf("  worst interpolation error %.2e rad\n", worst);
  EXPECT_LT(worst, kInterpolationBoundRad);
}

TEST(GeiToGseInterpolator, ExactAtNodesAndWithZeroSpacing) {
  GeiToGseInterpolator fast;
  const core::Tt2000Ns node = 123456 * 60 * kSecond;
  EXPECT_LE(
      (fast.at(node).matrix() - GeiToGse(node).geiJ2000ToGse().matrix()).cwiseAbs().maxCoeff(),
      4 * kEps);
  GeiToGseInterpolator exact(0);
  const core::Tt2000Ns t = node + 17 * kSecond + 3;
  EXPECT_EQ(exact.at(t).matrix(), GeiToGse(t).geiJ2000ToGse().matrix());
}

TEST(GeiToGseInterpolator, ResultDoesNotDependOnQueryOrder) {
  const core::Tt2000Ns t = 700'000'000LL * kSecond + 12'345'678;  // 2022
  GeiToGseInterpolator fresh, used;
  for (core::Tt2000Ns s = t - 300 * kSecond; s < t; s += 7 * kSecond) (void)used.at(s);
  (void)used.at(t + 86400 * kSecond);
  EXPECT_EQ(used.at(t).matrix(), fresh.at(t).matrix());
  // Before J2000 too (negative TT2000, node times rounded down).
  GeiToGseInterpolator a, b;
  (void)b.at(-1000 * kSecond);
  EXPECT_EQ(a.at(-59 * kSecond - 1).matrix(), b.at(-59 * kSecond - 1).matrix());
}

}  // namespace
}  // namespace staff::frames
