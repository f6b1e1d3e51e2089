// The FFT path of the deconvolver against its direct reference (directWindowValues), window by
// window: full, small and prepared blocks, in the interior, at the segment start and over flagged
// samples; tolerances derived from eps and the FFT size.
#include "calibration/BlockCorrelator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/SampleHistory.hpp"

namespace staff::calibration {
namespace {

using testing::makeCalibration;
using testing::makeSignal;
using testing::modelFor;
using testing::SignalSpec;

struct Setup {
  std::shared_ptr<const Calibration> cal;
  std::vector<CalInputSample> in;
  int nb = 3;
};

Setup setup(core::BitRate rate, int nshift, std::vector<int> flagged) {
  CalibrationParams p = CalibrationParams::caa(rate);
  p.nshift = nshift;
  const auto model = modelFor(rate);
  SignalSpec s;
  s.rate = rate;
  s.samples = 5 * p.nkern;
  s.spinPeriodS = 4.0;
  s.noiseVolts = 1e-3;
  s.flagged = std::move(flagged);
  return {makeCalibration(p, rate, model), makeSignal(s, model), 3};
}

// Tolerance of one window value: the FFT correlation bound c eps log2(m) ||x||_2 ||k||_2 with
// ||x||_2 <= sqrt(span) max|x| over the block (volts, or 1 for cos, sin and the mask) and ||k||_2
// the largest kernel norm (g or the fit weight u); 8 covers the transforms, the fold and the sum
// of two parts in a prepared block.
double tolerance(const Calibration& cal, const std::vector<CalInputSample>& in, int m,
                 std::int64_t span) {
  double kmax = 0.0;
  auto norm = [](const std::vector<double>& k) {
    double s = 0.0;
    for (double v : k) s += v * v;
    return std::sqrt(s);
  };
  for (const auto& comp : cal.kernels().components)
    for (const auto& k : comp.kernels) kmax = std::max(kmax, norm(k));
  kmax = std::max(kmax, norm(cal.kernels().fitWeight));
  double xmax = 1.0;
  for (const auto& s : in)
    for (double v : s.volts) xmax = std::max(xmax, std::abs(v));
  const double eps = std::numeric_limits<double>::epsilon();
  return 8.0 * eps * std::log2(static_cast<double>(m)) * std::sqrt(static_cast<double>(span)) *
         xmax * kmax;
}

void expectWindowsEqualDirect(const BlockCorrelator& b, const Calibration& cal,
                              const SampleHistory& h, int nb, std::int64_t k0, int count,
                              double tol, const std::string& what) {
  WindowValues fast(cal.params().nshift), ref(cal.params().nshift);
  const int d = cal.params().nshift;
  for (int w = 0; w < count; ++w) {
    b.load(w, h, fast);
    directWindowValues(cal, h, nb, k0 + w, ref);
    for (int r = 0; r < 12 * d; ++r)
      ASSERT_NEAR(fast.v[static_cast<std::size_t>(r)], ref.v[static_cast<std::size_t>(r)], tol)
          << what << " window " << k0 + w << " row " << r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        ASSERT_NEAR(fast.sums.gram(i, j), ref.sums.gram(i, j), tol) << what;
    for (int c = 0; c < 3; ++c)
      for (int j = 0; j < 3; ++j)
        ASSERT_NEAR(fast.sums.moments[c](j), ref.sums.moments[c](j), tol) << what;
    ASSERT_EQ(fast.sums.validCount, ref.sums.validCount) << what;
    ASSERT_EQ(fast.sums.phaseCount, ref.sums.phaseCount) << what;
  }
}

TEST(BlockCorrelator, FullAndSmallBlocksEqualDirectWindows) {
  for (int nshift : {1, 2, 4}) {
    const auto s = setup(core::BitRate::kNbr, nshift, {700, 701, 1900});
    const Calibration& cal = *s.cal;
    const int n = cal.params().nkern;
    SampleHistory h;
    h.append(s.in);
    DeconvolverOptions o;
    BlockCorrelator b(cal, o, s.nb, true);
    const std::string what = "nshift " + std::to_string(nshift);
    const double tol =
        tolerance(cal, s.in, b.fftSize(), static_cast<std::int64_t>(b.blockWindows()) * nshift + n);
    // A full block from the segment start (edge windows), one over the flagged samples, an interior
    // small block (a live packet's) and a block reaching past the received samples.
    b.compute(h, 0, b.blockWindows());
    expectWindowsEqualDirect(b, cal, h, s.nb, 0, b.blockWindows(), tol, what + " start");
    const std::int64_t kFlag = 600 / nshift;
    b.compute(h, kFlag, 40);
    expectWindowsEqualDirect(b, cal, h, s.nb, kFlag, 40, tol, what + " flagged");
    const std::int64_t kIn = (2 * n + 100) / nshift;
    b.compute(h, kIn, 30);
    expectWindowsEqualDirect(b, cal, h, s.nb, kIn, 30, tol, what + " interior");
    const std::int64_t kEnd = (5 * n - n / 2) / nshift;
    b.compute(h, kEnd, 20);
    expectWindowsEqualDirect(b, cal, h, s.nb, kEnd, 20, tol, what + " end");
  }
}

TEST(BlockCorrelator, PreparedBlocksEqualDirectWindows) {
  for (int nshift : {1, 2, 4}) {
    const auto s = setup(core::BitRate::kHbr, nshift, {});
    const Calibration& cal = *s.cal;
    const CalibrationParams& p = cal.params();
    const int n = p.nkern, d = p.nshift;
    BlockCorrelator b(cal, DeconvolverOptions{}, s.nb, true);
    ASSERT_TRUE(b.hasPreparedEngines());
    const std::string what = "nshift " + std::to_string(nshift);
    const double tol =
        tolerance(cal, s.in, b.fftSize(), static_cast<std::int64_t>(b.blockWindows()) * d + n);
    SampleHistory h;
    std::size_t received = 0;
    std::uint64_t prepared = 0;
    for (std::size_t packet :
         {std::size_t{2 * static_cast<std::size_t>(n)}, std::size_t{450}, std::size_t{300},
          std::size_t{451}, std::size_t{449}, std::size_t{200}}) {
      // The first incomplete window after `received` samples (what a kLow deconvolver left).
      const std::int64_t length = h.length();
      const std::int64_t k0 =
          length - n + p.firstKept() < 0 ? 0 : (length - n + p.firstKept()) / d + 1;
      const bool ready = b.prepare(h, k0);
      h.append(std::span(s.in).subspan(received, packet));
      received += packet;
      const std::int64_t num = h.length() - n + p.firstKept();
      const int count = static_cast<int>(num / d + 1 - k0);
      if (!ready || count <= 0) continue;
      ASSERT_TRUE(b.computePrepared(h, k0, count)) << what << " after " << received;
      ++prepared;
      expectWindowsEqualDirect(b, cal, h, s.nb, k0, count, tol,
                               what + " prepared after " + std::to_string(received));
      ASSERT_FALSE(b.computePrepared(h, k0, count)) << "a prepared part is used once";
    }
    EXPECT_EQ(b.preparedBlocks(), prepared) << what;
    EXPECT_GE(prepared, 4u) << what;
  }
}

TEST(BlockCorrelator, PreparedPartNeedsAnInteriorHistory) {
  const int nkern = CalibrationParams::caa(core::BitRate::kHbr).nkern;
  const auto s = setup(core::BitRate::kHbr, 2, {3 * nkern + 5});
  const Calibration& cal = *s.cal;
  const CalibrationParams& p = cal.params();
  BlockCorrelator b(cal, DeconvolverOptions{}, s.nb, true);
  SampleHistory h;
  EXPECT_FALSE(b.prepare(h, 0));  // nothing received: window 0 starts before the segment
  const auto upTo = [&](std::size_t len) {
    h.reset();
    h.append(std::span(s.in).first(len));
    return (static_cast<std::int64_t>(len) - p.nkern + p.firstKept()) / p.nshift + 1;
  };
  const std::int64_t k = upTo(static_cast<std::size_t>(2 * p.nkern));
  EXPECT_FALSE(b.prepare(h, k - 1)) << "window k - 1 is complete, not the first incomplete one";
  EXPECT_TRUE(b.prepare(h, k));
  // A flagged sample inside the window's received samples.
  const std::size_t flaggedAt = static_cast<std::size_t>(3 * nkern + 5);
  const std::int64_t kf = upTo(flaggedAt + 10);
  EXPECT_FALSE(b.prepare(h, kf));
}

}  // namespace
}  // namespace staff::calibration
