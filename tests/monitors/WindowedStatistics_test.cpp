// Tests of monitors/WindowedStatistics: mean and sigma against a direct computation over the same
// values, old bins leaving the window, precision with a large offset over many values, input rules.
#include "monitors/WindowedStatistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/Error.hpp"

namespace staff::monitors {
namespace {

constexpr core::Tt2000Ns kS = 1'000'000'000;

TEST(WindowedStatistics, EqualsADirectComputationOverTheBinsInTheWindow) {
  WindowedStatistics w(600.0, 10, "w");  // bins of 60 s
  std::mt19937 rng(2);
  std::normal_distribution<double> n(3.0, 0.5);
  std::vector<std::pair<core::Tt2000Ns, double>> values;
  for (int i = 0; i < 1500; ++i) {  // 1500 s at 1 s
    const core::Tt2000Ns t = 7 * kS + i * kS;
    values.emplace_back(t, n(rng));
    w.add(t, values.back().second);
  }
  // The window holds the bins of index >= floor(latest / 60 s) - 9.
  const core::Tt2000Ns latest = values.back().first;
  const core::Tt2000Ns from = (latest / (60 * kS) - 9) * 60 * kS;
  double sum = 0.0;
  std::size_t count = 0;
  for (const auto& [t, v] : values)
    if (t >= from) sum += v, ++count;
  const double mean = sum / static_cast<double>(count);
  double ss = 0.0;
  for (const auto& [t, v] : values)
    if (t >= from) ss += (v - mean) * (v - mean);
  const WindowSummary s = w.summary();
  EXPECT_EQ(s.count, count);
  EXPECT_NEAR(s.mean, mean, 1e-13);
  EXPECT_NEAR(s.sigma, std::sqrt(ss / static_cast<double>(count - 1)), 1e-13);
  // Later, with no new values, the old bins leave the window.
  EXPECT_LT(w.summary(latest + 300 * kS).count, count);
  EXPECT_EQ(w.summary(latest + 601 * kS).count, 0u);
}

// A day of 1 s values around 1 with 1e-4 scatter: Welford bins and Chan's merge keep the sigma
// to 1e-9 relative, where a naive sum of squares would lose most digits.
TEST(WindowedStatistics, KeepsPrecisionWithALargeMeanOverADay) {
  WindowedStatistics w(86400.0, 60, "w");
  double ss = 0.0;
  for (int i = 0; i < 86400; ++i) {
    const double d = 1e-4 * ((i % 2) ? 1.0 : -1.0);
    w.add(i * kS, 1.0 + d);
    ss += d * d;
  }
  const WindowSummary s = w.summary();
  EXPECT_EQ(s.count, 86400u);
  EXPECT_NEAR(s.mean, 1.0, 1e-14);
  EXPECT_NEAR(s.sigma / std::sqrt(ss / 86399.0), 1.0, 1e-9);
}

TEST(WindowedStatistics, NonFiniteValuesAndBadConfiguration) {
  WindowedStatistics w(3600.0, 60, "w");
  w.add(0, std::nan(""));
  w.add(kS, std::numeric_limits<double>::infinity());
  EXPECT_EQ(w.summary().count, 0u);
  w.add(2 * kS, 1.0);
  w.add(kS, 3.0);  // earlier than the latest: counted in the latest bin
  EXPECT_EQ(w.summary().count, 2u);
  EXPECT_DOUBLE_EQ(w.summary().mean, 2.0);
  w.reset();
  EXPECT_EQ(w.summary().count, 0u);
  EXPECT_THROW(WindowedStatistics(0.5, 60, "w"), core::ConfigError);
  EXPECT_THROW(WindowedStatistics(3600.0, 0, "w"), core::ConfigError);
}

}  // namespace
}  // namespace staff::monitors
