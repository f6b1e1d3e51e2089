// Tests of simulation/ResponseFilter: the overlap-save application of a continuous-time response
// against the exact answer for sinusoids (|alpha| and arg alpha at the tone), for both rates'
// models; block independence (the same sample from two overlapping blocks); noise density.
#include "simulation/ResponseFilter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "simulation/RandomStream.hpp"

namespace staff::simulation {
namespace {

using cd = std::complex<double>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

struct Case {
  core::BitRate rate;
  int oversampling;
  std::vector<double> tonesHz;
};

// The slow reference: the response of the model to cos(2 pi f t + p) is |a| cos(2 pi f t + p + arg
// a).
TEST(ResponseFilter, SinusoidsComeOutScaledByAlphaAtTheirFrequency) {
  for (const Case& c : {Case{core::BitRate::kNbr, 8, {0.25, 1.0, 6.0, 7.75, 11.0}},
                        Case{core::BitRate::kHbr, 4, {0.25, 1.5, 60.0, 120.0, 200.0}}}) {
    const auto model = calibration::InstrumentModelParams::unit(c.rate, 3, 1);
    const double rate = static_cast<double>(core::sampleRateHz(c.rate) * c.oversampling);
    const int history = ResponseFilter::historyFor(model, rate, 30.0);
    const int lookahead = 16 * c.oversampling;
    int length = 8192;
    while (length < 4 * (history + lookahead)) length *= 2;
    ResponseFilter filter(rate, history, lookahead, length,
                          [&](int, double f) { return calibration::instrumentResponse(model, f); },
                          {});
    const int valid = filter.validPerBlock();
    for (double f : c.tonesHz) {
      // Two consecutive blocks, starting anywhere (j0): the tone is not periodic in the block.
      const std::int64_t j0 = 12345;
      for (int block = 0; block < 2; ++block) {
        const std::int64_t first = j0 + static_cast<std::int64_t>(block) * valid - history;
        std::vector<double> in(static_cast<std::size_t>(length)),
            out(static_cast<std::size_t>(valid));
        for (int i = 0; i < length; ++i)
          in[i] = std::cos(kTwoPi * f * static_cast<double>(first + i) / rate + 0.3);
        filter.apply(0, in, {}, out);
        const cd a = calibration::instrumentResponse(model, f);
        double worst = 0.0;
        for (int i = 0; i < valid; ++i) {
          const double t = static_cast<double>(first + history + i) / rate;
          const double want = std::abs(a) * std::cos(kTwoPi * f * t + 0.3 + std::arg(a));
          worst = std::max(worst, std::abs(out[i] - want));
        }
        // The bound: the response stops at F/2 where |H(F/2)| is not exactly 0, so the discrete
        // impulse response rings like a sinc of height |H(F/2)| / |H|max decaying as 1/(pi n); the
        // lookahead cuts it at n = lookahead (1e-10 at NBR, 3e-8 at HBR with F = 1800 Hz). Plus the
        // FFT's rounding (eps log2 L) and the e^-30 tail of the slowest pole: 1e-12.
        const double nyquist =
            std::abs(calibration::instrumentResponse(model, rate / 2.0)) / model.gainVPerNt;
        const double bound = 4.0 * nyquist / (std::numbers::pi * lookahead) + 1e-12;
        EXPECT_LT(worst / model.gainVPerNt, bound)
            << core::bitRateName(c.rate) << " f = " << f << " block " << block;
      }
    }
  }
}

TEST(ResponseFilter, HistoryCoversTheSlowestPole) {
  const auto nbr = calibration::InstrumentModelParams::nominal(core::BitRate::kNbr);
  // 0.3 Hz high-pass: tau = 0.53 s, 30 tau at 200 Hz = 3183 samples.
  EXPECT_EQ(ResponseFilter::historyFor(nbr, 200.0, 30.0),
            static_cast<int>(std::ceil(30.0 / (kTwoPi * 0.3) * 200.0)));
}

// White unit noise through G = H b_n sqrt(F/2): the output's one-sided PSD is |H|^2 b_n^2.
TEST(ResponseFilter, NoiseHasTheRequestedDensity) {
  const double rate = 200.0;
  const int length = 8192, history = 1024, lookahead = 64;
  const double density = 2e-3;  // V/sqrt(Hz) with H = 1
  ResponseFilter filter(
      rate, history, lookahead, length, [](int, double) { return cd(1.0, 0.0); },
      [&](int, double) { return density; });
  std::vector<double> zero(static_cast<std::size_t>(length), 0.0),
      white(static_cast<std::size_t>(length));
  double sum2 = 0.0;
  std::size_t n = 0;
  for (int block = 0; block < 8; ++block) {
    for (int i = 0; i < length; ++i)
      white[i] = RandomStream::normalAt(7, static_cast<std::uint64_t>(block * length + i));
    std::vector<double> out(static_cast<std::size_t>(filter.validPerBlock()));
    filter.apply(2, zero, white, out);
    for (double v : out) sum2 += v * v;
    n += out.size();
  }
  // Variance = density^2 (F/2) minus the DC bin; 8 x 7104 samples: 1.3% standard error of sum2.
  const double variance = sum2 / static_cast<double>(n);
  EXPECT_NEAR(variance / (density * density * rate / 2.0), 1.0, 0.05);
}

}  // namespace
}  // namespace staff::simulation
