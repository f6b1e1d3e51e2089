// Tests of calibration/WelchPsd: Parseval (white noise level) and a sinusoid's power.
#include "calibration/WelchPsd.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

namespace staff::calibration {
namespace {

TEST(WelchPsd, WhiteNoiseLevelIsTwoSigmaSquaredOverFs) {
  const double fs = 450.0, sigma = 0.3;
  WelchPsd w(256, fs);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, sigma);
  for (int i = 0; i < 256 * 200; ++i) w.add({n(rng), n(rng), 0.0});
  const auto r = w.take();
  EXPECT_EQ(r.segments, 399);
  double mean = 0;
  for (std::size_t k = 1; k + 1 < r.psd[0].size(); ++k) mean += r.psd[0][k];
  mean /= static_cast<double>(r.psd[0].size() - 2);
  // One-sided white noise density 2 sigma^2 / fs; 399 segments x 127 bins average to ~0.5%.
  EXPECT_NEAR(mean / (2 * sigma * sigma / fs), 1.0, 0.02);
  EXPECT_DOUBLE_EQ(r.frequencyHz.back(), fs / 2);
}

TEST(WelchPsd, SinusoidPowerIntegratesToHalfTheSquaredAmplitude) {
  const double fs = 25.0, a = 2.0, f = 3.0;
  WelchPsd w(512, fs);
  for (int i = 0; i < 512 * 20; ++i)
    w.add({a * std::sin(2 * std::numbers::pi * f * i / fs), 0.0, 0.0});
  const auto r = w.take();
  double power = 0;
  for (double p : r.psd[0]) power += p * fs / 512;
  // Hann leakage keeps the power in a few bins around f; the sum is the variance a^2/2.
  EXPECT_NEAR(power, a * a / 2, 0.01 * a * a / 2);
}

TEST(WelchPsd, SegmentsWithNaNAreLeftOut) {
  WelchPsd w(64, 25.0);
  for (int i = 0; i < 64 * 10; ++i) w.add({i == 100 ? std::nan("") : 1.0, 0.0, 0.0});
  EXPECT_EQ(w.take().segments, 19 - 2);  // the NaN lies in two overlapping segments
}

}  // namespace
}  // namespace staff::calibration
