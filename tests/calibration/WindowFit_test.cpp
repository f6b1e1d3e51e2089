// solveWindowFit (written-out 3x3 Cholesky, exact condition number) against its reference
// solveWindowFitLdlt (Eigen's pivoted LDLT and rcond estimate): same decisions, same solution to
// rounding, on Gram matrices of real spin-tone windows and on degenerate ones.
#include "calibration/WindowFit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace staff::calibration {
namespace {

// Sums of a window of n samples at fs with spin period T, weights u_j (Gaussian of width sigma
// samples, or uniform when sigma = 0), valid samples [from, n).
WindowSums windowSums(int n, double fs, double periodS, double sigma, int from, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 0.1);
  WindowSums s;
  for (int j = from; j < n; ++j) {
    const double u = sigma > 0 ? std::exp(-0.5 * std::pow((j - n / 2) / sigma, 2)) : 1.0;
    const double ph = 2 * std::numbers::pi * j / (periodS * fs) + 0.3;
    const Eigen::Vector3d b(1.0, std::cos(ph), std::sin(ph));
    s.gram += u * b * b.transpose();
    for (int c = 0; c < 3; ++c) s.moments[c] += u * (0.2 * c + std::cos(ph + c) + noise(rng)) * b;
    ++s.validCount;
  }
  s.phaseCount = s.validCount;
  return s;
}

void expectSameFit(const WindowSums& s, double periodS, double fs) {
  const WindowFit fast = solveWindowFit(s, FitModel::kSpinTone, periodS, fs);
  const WindowFit ref = solveWindowFitLdlt(s, FitModel::kSpinTone, periodS, fs);
  ASSERT_EQ(fast.spinFitted, ref.spinFitted);
  EXPECT_EQ(fast.flags, ref.flags);
  // Backward-stable solves of the same system: differences bounded by c eps cond |theta|.
  const double eps = std::numeric_limits<double>::epsilon();
  const Eigen::Matrix3d inv = s.gram.inverse();
  const double cond = s.gram.lpNorm<1>() * inv.lpNorm<1>();
  for (int c = 0; c < 3; ++c) {
    const double scale = std::max(1.0, ref.theta[c].norm());
    EXPECT_LE((fast.theta[c] - ref.theta[c]).norm(), 64 * eps * cond * scale) << "component " << c;
  }
}

TEST(WindowFit, EqualsLdltOnSpinToneWindows) {
  std::mt19937 rng(7);
  // CAA HBR (Gaussian weights), THEMIS-like uniform weights, and windows at a segment edge where
  // only the last part is valid (at least one spin period, the rule's minimum).
  expectSameFit(windowSums(4096, 450.0, 2.3, 4096 / 6.0, 0, rng), 2.3, 450.0);
  expectSameFit(windowSums(1024, 25.0, 4.0, 1024 / 6.0, 0, rng), 4.0, 25.0);
  expectSameFit(windowSums(3600, 450.0, 4.0, 0.0, 0, rng), 4.0, 450.0);
  expectSameFit(windowSums(4096, 450.0, 2.3, 4096 / 6.0, 4096 - 1035, rng), 2.3, 450.0);
  expectSameFit(windowSums(1024, 25.0, 4.0, 1024 / 6.0, 1024 - 100, rng), 4.0, 25.0);
}

TEST(WindowFit, RejectsSingularGramLikeLdlt) {
  // Constant phase: cos and sin columns proportional to the ones column, rank 1.
  WindowSums s;
  for (int j = 0; j < 2000; ++j) {
    const Eigen::Vector3d b(1.0, std::cos(0.4), std::sin(0.4));
    s.gram += b * b.transpose();
    for (int c = 0; c < 3; ++c) s.moments[c] += (1.0 + c) * b;
  }
  s.validCount = s.phaseCount = 2000;
  const WindowFit fast = solveWindowFit(s, FitModel::kSpinTone, 4.0, 25.0);
  const WindowFit ref = solveWindowFitLdlt(s, FitModel::kSpinTone, 4.0, 25.0);
  EXPECT_FALSE(fast.spinFitted);
  EXPECT_FALSE(ref.spinFitted);
  EXPECT_EQ(fast.flags, ref.flags);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(fast.theta[c], ref.theta[c]);  // the same mean fallback
}

TEST(WindowFit, RulesBeforeTheSolveAreShared) {
  std::mt19937 rng(11);
  WindowSums s = windowSums(1024, 25.0, 4.0, 1024 / 6.0, 0, rng);
  // Unknown period, too few samples, a sample without phase, the mean model, no valid sample.
  for (const double period : {std::nan(""), -1.0, 1000.0}) {
    EXPECT_FALSE(solveWindowFit(s, FitModel::kSpinTone, period, 25.0).spinFitted);
  }
  s.phaseCount -= 1;
  EXPECT_FALSE(solveWindowFit(s, FitModel::kSpinTone, 4.0, 25.0).spinFitted);
  s.phaseCount += 1;
  const WindowFit mean = solveWindowFit(s, FitModel::kMean, 4.0, 25.0);
  EXPECT_FALSE(mean.spinFitted);
  EXPECT_EQ(mean.flags, 0u);
  EXPECT_DOUBLE_EQ(mean.theta[1](0), s.moments[1](0) / s.gram(0, 0));
  s.validCount = 0;
  EXPECT_EQ(solveWindowFit(s, FitModel::kSpinTone, 4.0, 25.0).flags, core::kNoSpinFit);
}

}  // namespace
}  // namespace staff::calibration
