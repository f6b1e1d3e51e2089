// The overlap-save correlator against direct correlation (KFR's reference_dft idea): every lag t d
// of sum_j K_j X[t d + j], for decimations 1, 2 (the SSE paths), 3 and 4 (the general fold), power-
// of-two and 5-smooth sizes, with a tolerance derived from eps and the FFT size.
#include "calibration/OverlapSaveCorrelator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace staff::calibration {
namespace {

double norm2(const std::vector<double>& v) {
  long double s = 0;
  for (double x : v) s += static_cast<long double>(x) * x;
  return static_cast<double>(std::sqrt(s));
}

struct Size {
  int m, d, taps;
};

TEST(OverlapSaveCorrelator, EqualsDirectCorrelationAtEveryDecimatedLag) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const Size sz : {Size{64, 1, 20}, Size{1024, 1, 300}, Size{96, 2, 33}, Size{2560, 2, 1024},
                        Size{120, 3, 31}, Size{360, 4, 100}, Size{1280, 4, 1024}}) {
    OverlapSaveCorrelator c(sz.m, sz.d, FftEffort::kEstimate);
    ASSERT_EQ(c.foldedSize(), sz.m / sz.d);
    std::vector<double> x(static_cast<std::size_t>(sz.m)), k(static_cast<std::size_t>(sz.taps));
    for (double& v : x) v = g(rng);
    for (double& v : k) v = g(rng) * 1e-3;  // kernels and sequences of different scales
    const auto ks = c.kernelSpectrum(k);
    std::copy(x.begin(), x.end(), c.time());
    c.transform();
    // Lags whose kernel fits in the block without wrapping around m.
    const int count = std::min((sz.m - sz.taps) / sz.d + 1, c.foldedSize());
    std::vector<double> got(static_cast<std::size_t>(count));
    c.correlate(c.spectrum(), ks, 0, count, got.data());
    // Error bound of FFT-based correlation (forward, product, inverse): a small multiple of
    // eps log2(m) ||X||_2 ||K||_2 on every output; 4 covers the three transforms and the fold.
    const double eps = std::numeric_limits<double>::epsilon();
    const double tol = 4.0 * eps * std::log2(static_cast<double>(sz.m)) * norm2(x) * norm2(k);
    double worst = 0.0, typical = 0.0;
    for (int t = 0; t < count; ++t) {
      long double ref = 0;
      for (int j = 0; j < sz.taps; ++j)
        ref += static_cast<long double>(k[static_cast<std::size_t>(j)]) *
               x[static_cast<std::size_t>(t * sz.d + j)];
      worst =
          std::max(worst, std::abs(got[static_cast<std::size_t>(t)] - static_cast<double>(ref)));
      typical = std::max(typical, std::abs(static_cast<double>(ref)));
    }
    EXPECT_LE(worst, tol) << "m " << sz.m << " d " << sz.d;
    EXPECT_GT(typical, 100.0 * tol) << "the outputs are not all tiny";  // the test can fail
    // A window of lags from `first` equals the same lags of the whole.
    const int first = count / 3, part = count - first;
    std::vector<double> sub(static_cast<std::size_t>(part));
    c.correlate(c.spectrum(), ks, first, part, sub.data());
    for (int t = 0; t < part; ++t)
      ASSERT_EQ(sub[static_cast<std::size_t>(t)], got[static_cast<std::size_t>(first + t)])
          << "m " << sz.m;
  }
}

TEST(OverlapSaveCorrelator, RepeatsBitForBit) {
  // The same sizes, kernel and sequence give the same bits in a second instance (kEstimate plans).
  std::vector<double> x(1280), k(300);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.01 * static_cast<double>(i * i));
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = std::cos(0.3 * static_cast<double>(i));
  std::vector<double> a(100), b(100);
  for (std::vector<double>* out : {&a, &b}) {
    OverlapSaveCorrelator c(1280, 2, FftEffort::kEstimate);
    const auto ks = c.kernelSpectrum(k);
    std::copy(x.begin(), x.end(), c.time());
    c.transform();
    c.correlate(c.spectrum(), ks, 5, 100, out->data());
  }
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace staff::calibration
