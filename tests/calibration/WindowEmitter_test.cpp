// The window fit and output: y = a - theta . p per kept sample with the fit of the window's sums,
// the input flags carried, kEdge and kFlaggedInWindow on the windows that have them, and no output
// past the received samples.
#include "calibration/WindowEmitter.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <random>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/SampleHistory.hpp"

namespace staff::calibration {
namespace {

using testing::makeCalibration;
using testing::makeSignal;
using testing::modelFor;
using testing::SignalSpec;

TEST(WindowEmitter, OutputsTheFittedWindowWithItsFlags) {
  const auto rate = core::BitRate::kNbr;
  const CalibrationParams p = CalibrationParams::caa(rate);
  const auto model = modelFor(rate);
  const auto cal = makeCalibration(p, rate, model);
  SignalSpec s;
  s.rate = rate;
  s.samples = 3 * p.nkern + 1;  // the last window has one sample of its Nshift
  s.flagged = {2 * p.nkern};
  const auto in = makeSignal(s, model);
  SampleHistory h;
  h.append(in);
  WindowEmitter e(*cal);
  WindowValues wv(p.nshift);
  const int d = p.nshift, n = p.nkern;
  const std::int64_t windows = (h.length() + d - 1) / d;
  std::vector<CalOutputSample> out;
  std::int64_t edges = 0, flaggedWindows = 0;
  for (std::int64_t k = 0; k < windows; ++k) {
    directWindowValues(*cal, h, 3, k, wv);
    const std::size_t before = out.size();
    e.emit(k, wv, h, out);
    const std::int64_t s0 = cal->windowStart(k);
    const std::size_t expected =
        static_cast<std::size_t>(std::min<std::int64_t>(d, h.length() - k * d));
    ASSERT_EQ(out.size() - before, expected) << "window " << k;
    const double period = h.period()[h.at(std::clamp<std::int64_t>(s0 + n / 2, 0, h.length() - 1))];
    const WindowFit fit = solveWindowFit(wv.sums, p.fit, period, cal->sampleRateHz());
    const bool edge = s0 < 0 || s0 + n > h.length();
    const bool flagged = s0 <= 2 * n && 2 * n < s0 + n;
    edges += edge ? 1 : 0;
    flaggedWindows += flagged ? 1 : 0;
    for (std::size_t o = before; o < out.size(); ++o) {
      const CalOutputSample& y = out[o];
      const int q = static_cast<int>(o - before);
      ASSERT_EQ(y.index, k * d + q);
      for (int c = 0; c < 3; ++c) {
        const int cq = c * d + q;
        double ref = wv.a(cq);
        for (int b = 0; b < 3; ++b) ref -= fit.theta[c](b) * wv.p(cq, b);
        ASSERT_EQ(y.bNt[c], ref) << "window " << k;  // the same operations: the same bits
      }
      const auto& x = in[static_cast<std::size_t>(y.index)];
      ASSERT_EQ(y.flags & x.flags, x.flags) << "the input flags are carried";
      ASSERT_EQ((y.flags & core::kEdge) != 0, edge) << "window " << k;
      ASSERT_EQ((y.flags & core::kFlaggedInWindow) != 0, flagged) << "window " << k;
      ASSERT_EQ(y.fitPhaseRad, x.fitPhaseRad);
    }
  }
  EXPECT_GT(edges, 2);
  EXPECT_GT(flaggedWindows, 100);
}

// SpinToneTracker::product is the complex operator's arithmetic without its NaN check: the same
// bits for finite operands over a wide range of magnitudes and signs (it fails if an FMA
// contraction or another association creeps in).
TEST(SpinToneTracker, ProductGivesTheBitsOfTheComplexOperator) {
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-60, 60);
  const auto value = [&] { return std::ldexp(mantissa(rng), exponent(rng)); };
  int differing = 0;
  for (int i = 0; i < 200000; ++i) {
    // Near-cancelling pairs too: where ac and bd are close, any other rounding shows.
    const std::complex<double> a(value(), value());
    std::complex<double> b(value(), value());
    if (i % 4 == 0) b = std::complex<double>(a.imag(), a.real() * (1.0 + 1e-9 * mantissa(rng)));
    const std::complex<double> want = a * b, got = SpinToneTracker::product(a, b);
    if (std::bit_cast<std::uint64_t>(want.real()) != std::bit_cast<std::uint64_t>(got.real()) ||
        std::bit_cast<std::uint64_t>(want.imag()) != std::bit_cast<std::uint64_t>(got.imag()))
      ++differing;
  }
  EXPECT_EQ(differing, 0);
  // A NaN operand gives a NaN product (the operator's recovery applies to infinities only).
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto p = SpinToneTracker::product({nan, nan}, {1.0, 2.0});
  EXPECT_TRUE(std::isnan(p.real()) && std::isnan(p.imag()));
}

}  // namespace
}  // namespace staff::calibration
