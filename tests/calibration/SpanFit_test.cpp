// The spin fit over a span of windows (issue 15, docs/calibration.md 9): the combined sums are the
// fit sums of the effective weight (the fit window convolved with the span's Kaiser comb), built
// here sample by sample; its second moment is KernelSet::fitMoment2; the span's leakage at a wave
// near the spin frequency is what the preset's figures say; and the emitter holds exactly
// fitSpanDelay() windows.
#include "calibration/SpanFit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/SampleHistory.hpp"
#include "calibration/WindowEmitter.hpp"

namespace staff::calibration {
namespace {

using testing::makeCalibration;
using testing::makeSignal;
using testing::modelFor;
using testing::SignalSpec;

// The effective weight of window k's span fit, by segment index (0 outside the windows of the
// segment): sum_m c_m u(i - start(k + m S)) over the windows 0 <= k + m S <= last.
std::vector<double> effectiveWeight(const Calibration& cal, std::int64_t k, std::int64_t last,
                                    std::int64_t length) {
  const KernelSet& ks = cal.kernels();
  const int n = cal.params().nkern;
  const auto m = static_cast<std::int64_t>(ks.fitSpanTaps.size() / 2);
  std::vector<double> u(static_cast<std::size_t>(length), 0.0);
  for (std::int64_t i = -m; i <= m; ++i) {
    const std::int64_t w = k + i * ks.fitSpanStep;
    if (w < 0 || w > last) continue;
    for (int j = 0; j < n; ++j) {
      const std::int64_t x = cal.windowStart(w) + j;
      if (x >= 0 && x < length)
        u[static_cast<std::size_t>(x)] +=
            ks.fitSpanTaps[static_cast<std::size_t>(i + m)] * ks.fitWeight[j];
    }
  }
  return u;
}

TEST(SpanFit, CombinedSumsAreTheEffectiveWeightsSums) {
  const auto rate = core::BitRate::kNbr;
  const CalibrationParams p = CalibrationParams::staff(rate);
  ASSERT_TRUE(p.fitSpan.enabled());
  const auto model = modelFor(rate);
  const auto cal = makeCalibration(p, rate, model);
  const KernelSet& ks = cal->kernels();
  ASSERT_EQ(ks.fitSpanTaps.size(), 41u);  // 80 s in steps of 2 s
  EXPECT_EQ(ks.fitSpanStep, 25);
  EXPECT_EQ(ks.fitSpanDelay(), 500);  // windows: 1000 samples, 40 s
  SignalSpec s;
  s.rate = rate;
  s.samples = 6 * p.nkern;
  s.flagged = {3000, 3001, 4500};
  s.waves = {{0, 0.2, 2.0, 0.3}};
  const auto in = makeSignal(s, model);
  SampleHistory h;
  h.append(in);
  SpanFit span(ks);
  WindowValues wv(p.nshift);
  const std::int64_t windows = (h.length() + p.nshift - 1) / p.nshift, d = ks.fitSpanDelay();
  auto check = [&](std::int64_t k, std::int64_t last) {
    const WindowSums got = span.combined(k, last);
    const std::vector<double> u = effectiveWeight(*cal, k, last, h.length());
    Eigen::Matrix3d gram = Eigen::Matrix3d::Zero();
    std::array<Eigen::Vector3d, 3> moments{};
    for (auto& mo : moments) mo.setZero();
    for (std::int64_t i = 0; i < h.length(); ++i) {
      const CalInputSample& x = in[static_cast<std::size_t>(i)];
      if (x.flags & core::kBadInputMask) continue;
      const Eigen::Vector3d b(1.0, std::cos(x.fitPhaseRad), std::sin(x.fitPhaseRad));
      gram += u[static_cast<std::size_t>(i)] * b * b.transpose();
      for (int c = 0; c < 3; ++c) moments[c] += u[static_cast<std::size_t>(i)] * x.volts[c] * b;
    }
    EXPECT_LE((got.gram - gram).cwiseAbs().maxCoeff(), 1e-12 * gram.cwiseAbs().maxCoeff()) << k;
    for (int c = 0; c < 3; ++c)
      EXPECT_LE((got.moments[c] - moments[c]).cwiseAbs().maxCoeff(),
                1e-11 * moments[c].cwiseAbs().maxCoeff() + 1e-15)
          << k << " component " << c;
    EXPECT_EQ(got.validCount, got.phaseCount);
  };
  for (std::int64_t w = 0; w < windows; ++w) {
    directWindowValues(*cal, h, 3, w, wv);
    span.push(w, wv);
    // As the emitter asks: window k when window k + M S is given (the span cut at the segment's
    // start for k < M S; whole in the middle, around the flagged samples).
    const std::int64_t k = w - d;
    if (k == 0 || k == 300 || k == 1000 || k == 1500 || k == 2000) check(k, w);
  }
  // At the segment's end, the span cut.
  for (std::int64_t k : {windows - 400, windows - 1}) check(k, windows - 1);
}

TEST(SpanFit, SecondMomentIsTheEffectiveWeights) {
  for (const std::string preset : {"caa", "staff"}) {
    for (auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
      const auto cal =
          makeCalibration(CalibrationParams::preset(preset, rate), rate, modelFor(rate));
      const KernelSet& ks = cal->kernels();
      const double fs = cal->sampleRateHz();
      const std::int64_t d = ks.fitSpanDelay(), n = cal->params().nkern;
      // Window k of a long enough segment, its span whole (window k - d starts at sample 0 or
      // after).
      const std::int64_t k = d + n, length = cal->windowStart(k + d) + n + 1;
      const std::vector<double> u =
          ks.fitSpanTaps.empty() ? std::vector<double>() : effectiveWeight(*cal, k, k + d, length);
      double sum = 0.0, second = 0.0;
      const double centre =
          static_cast<double>(cal->windowStart(k)) + static_cast<double>(n - 1) / 2.0;
      for (std::int64_t i = 0; i < (u.empty() ? n : length); ++i) {
        const double w =
            u.empty() ? ks.fitWeight[static_cast<std::size_t>(i)] : u[static_cast<std::size_t>(i)];
        const double tau =
            (static_cast<double>(i) - (u.empty() ? static_cast<double>(n - 1) / 2.0 : centre)) / fs;
        sum += w;
        second += w * tau * tau;
      }
      EXPECT_NEAR(ks.fitMoment2, second / sum, 1e-9 * second / sum) << preset << " " << fs;
      std::printf("%s %s: fit weight rms width %.2f s (span delay %lld windows)\n", preset.c_str(),
                  std::string(core::bitRateName(rate)).c_str(), std::sqrt(ks.fitMoment2),
                  static_cast<long long>(d));
    }
  }
}

TEST(SpanFit, TheEmitterHoldsTheSpansDelay) {
  const auto rate = core::BitRate::kNbr;
  const CalibrationParams p = CalibrationParams::staff(rate);
  const auto model = modelFor(rate);
  const auto cal = makeCalibration(p, rate, model);
  SignalSpec s;
  s.rate = rate;
  s.samples = 4 * p.nkern + 1;
  const auto in = makeSignal(s, model);
  SampleHistory h;
  h.append(in);
  WindowEmitter e(*cal);
  EXPECT_EQ(e.delay(), 500);
  WindowValues wv(p.nshift);
  std::vector<CalOutputSample> out;
  const std::int64_t windows = (h.length() + p.nshift - 1) / p.nshift;
  for (std::int64_t k = 0; k < windows; ++k) {
    directWindowValues(*cal, h, 3, k, wv);
    e.emit(k, wv, h, out);
    // Window k - 500 is output with window k: nothing before window 500.
    EXPECT_EQ(out.size(), static_cast<std::size_t>(std::max<std::int64_t>(0, k - 499) * p.nshift))
        << k;
    EXPECT_EQ(e.held(), std::min<std::int64_t>(k + 1, 500));
  }
  while (e.finishOne(h, out)) {
  }
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].index, static_cast<std::int64_t>(i));
    // EDGE where the span (windows k -+ 500) leaves the segment: 1000 + 511 samples at each end.
    const std::int64_t k = static_cast<std::int64_t>(i) / 2;
    const bool edge =
        cal->windowStart(k - 500) < 0 || cal->windowStart(k + 500) + p.nkern > s.samples;
    EXPECT_EQ((out[i].flags & core::kEdge) != 0, edge) << i;
  }
}

}  // namespace
}  // namespace staff::calibration

namespace staff::calibration {
namespace {

// The weight of the window's own fit: 1 where the span's is not a spin fit, 0 up to change_nt of
// tone difference (nT: volts over |alpha| at the spin frequency, the worst component), then
// linear to 1 at twice it; the blend of the coefficients and whose flags.
TEST(SpanFit, OwnFitWeightFollowsTheToneDifference) {
  WindowFit span, own;
  span.spinFitted = own.spinFitted = true;
  const std::array<std::complex<double>, 3> alpha{std::complex<double>(0.0, 0.02), 0.02, 0.02};
  EXPECT_EQ(ownFitWeight(span, own, 2.0, alpha), 0.0);
  own.theta[1] = Eigen::Vector3d(0.0, 0.03, 0.04);  // 0.05 V = 2.5 nT on component 1
  EXPECT_NEAR(ownFitWeight(span, own, 2.0, alpha), 0.25, 1e-12);
  EXPECT_EQ(ownFitWeight(span, own, 0.0, alpha), 0.0);  // off
  EXPECT_EQ(ownFitWeight(span, own, 1.0, alpha), 1.0);  // from twice the threshold
  own.theta[1] *= 0.1;
  EXPECT_EQ(ownFitWeight(span, own, 2.0, alpha), 0.0);  // 0.25 nT: below
  WindowFit noSpin;
  noSpin.flags = core::kNoSpinFit;
  EXPECT_EQ(ownFitWeight(noSpin, own, 2.0, alpha), 1.0);
  own.flags = core::kNoSpinFit;
  const WindowFit mid = blendFits(span, own, 0.5);
  EXPECT_NEAR(mid.theta[1](1), 0.0015, 1e-15);
  EXPECT_EQ(mid.flags, span.flags);
  EXPECT_EQ(blendFits(span, own, 0.75).flags, core::kNoSpinFit);
  EXPECT_EQ(blendFits(span, own, 0.0).theta[1], span.theta[1]);
}

}  // namespace
}  // namespace staff::calibration
