// The tone tracking's stride (CalibrationParams::toneTrackingStride, docs/calibration.md 10): the
// staff preset evaluates the tracking every M windows and extrapolates between. Against the
// tracking of every window (M = 1, the definition of before) on a stream whose spin-plane field
// changes fast (1000 nT in 40 s, once smooth and once a ramp with corners, under waves and noise),
// the outputs differ by a small fraction of the output rms and of the error both definitions leave
// against the truth, and the flags move only near where a window's flag changes.
#include "calibration/SpinToneTracker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <vector>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/StreamingDeconvolver.hpp"

namespace staff::calibration {
namespace {

using testing::makeCalibration;
using testing::modelFor;

// The spin-plane field's change (nT, and nT/s) at t: from 0 to 1000 nT over 40 s from `at`,
// tanh (peak 50 nT/s) or linear (25 nT/s, corners at `at` and `at` + 40 s).
struct Change {
  bool tanh = true;
  double at = 0.0;
  double value(double t) const {
    const double u = t - at;
    if (tanh) return 500.0 * (1.0 + std::tanh((u - 20.0) / 10.0));
    return u < 0 ? 0.0 : (u > 40.0 ? 1000.0 : 25.0 * u);
  }
  double rate(double t) const {
    const double u = t - at;
    if (tanh) {
      const double c = std::cosh((u - 20.0) / 10.0);
      return 50.0 / (c * c);
    }
    return u < 0 || u > 40.0 ? 0.0 : 25.0;
  }
};

// Volts of a spin-plane field B(t) (a 50 nT constant part and the change, along one azimuth)
// spinning at 4 s, through the model instrument to first order in its envelope's change (alpha B
// - i alpha' dB/dt: the response the tracker corrects), with waves of 1-2 nT and noise. Also the
// wave-only truth per component (the waves in nT).
struct Stream {
  std::vector<CalInputSample> in;
  std::vector<std::array<double, 3>> waves;
};

Stream makeStream(core::BitRate rate, const std::array<InstrumentModelParams, 3>& m,
                  const Change& change, double seconds) {
  const double fs = static_cast<double>(core::sampleRateHz(rate));
  const double period = 4.0, f = 1.0 / period;
  const auto n = static_cast<std::size_t>(seconds * fs);
  std::array<std::complex<double>, 3> alpha, dAlpha;  // at the spin frequency, per omega
  for (int c = 0; c < 3; ++c) {
    const double h = 0.01 * f;
    alpha[c] = instrumentResponse(m[c], f);
    dAlpha[c] = (instrumentResponse(m[c], f + h) - instrumentResponse(m[c], f - h)) /
                (2.0 * std::numbers::pi * 2.0 * h);
  }
  struct Line {
    int c;
    double hz, nt, phase;
  };
  const Line lines[] = {{0, 0.7, 1.0, 0.2}, {1, 1.3, 2.0, 1.1}, {2, 3.1, 1.5, -0.6},
                        {1, 0.5, 1.0, 0.4}, {2, 6.0, 1.0, 2.0}, {0, 2.2, 1.2, -1.3}};
  std::array<std::complex<double>, 3> lineAlpha[6];
  for (int i = 0; i < 6; ++i)
    for (int c = 0; c < 3; ++c) lineAlpha[i][c] = instrumentResponse(m[c], lines[i].hz);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  Stream s;
  s.in.resize(n);
  s.waves.resize(n);
  const std::complex<double> azimuth = std::polar(1.0, -0.7);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    const double phi = 0.3 + 2.0 * std::numbers::pi * t / period;
    const double b = 50.0 + change.value(t), db = change.rate(t);
    const std::complex<double> e = std::polar(1.0, phi + std::numbers::pi / 4);
    CalInputSample& x = s.in[k];
    for (int c = 0; c < 3; ++c) {
      // DSS x = SCS y carries cos(psi - a), DSS y = SCS z -sin(psi - a) (TestSignals.hpp).
      std::complex<double> tone = 0.0, dTone = 0.0;
      if (c > 0) {
        const std::complex<double> dir = c == 1 ? azimuth : azimuth * std::complex<double>(0, 1);
        tone = b * dir;
        dTone = db * dir;
      }
      double v = 0.01 * (c + 1) +
                 ((alpha[c] * tone - std::complex<double>(0, 1) * dAlpha[c] * dTone) * e).real();
      double w = 0.0;
      for (int i = 0; i < 6; ++i) {
        if (lines[i].c != c) continue;
        const std::complex<double> z =
            std::polar(lines[i].nt, 2.0 * std::numbers::pi * lines[i].hz * t + lines[i].phase);
        w += z.real();
        v += (lineAlpha[i][c] * z).real();
      }
      x.volts[c] = v + 2e-4 * noise(rng);
      s.waves[k][c] = w;
    }
    x.fitPhaseRad = phi;
    x.spinPeriodS = period;
  }
  return s;
}

std::vector<CalOutputSample> calibrate(const CalibrationParams& p, core::BitRate rate,
                                       const std::array<InstrumentModelParams, 3>& m,
                                       const std::vector<CalInputSample>& in) {
  const auto cal = makeCalibration(p, rate, m);
  StreamingDeconvolver d(cal);
  std::vector<CalOutputSample> out;
  d.process(in, out);
  d.flush(out);
  return out;
}

// The stride's difference from every window's tracking, relative to the output rms: at most 1e-3
// of it in rms and 1e-2 at worst over the samples without EDGE (measured: see the printout), and at
// most 2 % of the error against the waves that the tracking of every window leaves through the
// change (so it moves no figure of docs/calibration.md 10 by more than that), against a 0.1 %
// accuracy aim (the paper) for steady waves; the flags differ on at most 2 % of the samples
// (SPIN_TONE_CHANGING held for M windows).
TEST(SpinToneTracker, StrideStaysCloseToTheTrackingOfEveryWindow) {
  for (const auto rate : {core::BitRate::kHbr, core::BitRate::kNbr}) {
    for (const bool tanh : {true, false}) {
      const auto m = modelFor(rate);
      const double seconds = rate == core::BitRate::kHbr ? 90.0 : 320.0;
      const Change change{tanh, rate == core::BitRate::kHbr ? 30.0 : 140.0};
      const Stream s = makeStream(rate, m, change, seconds);
      CalibrationParams every = CalibrationParams::staff(rate);
      ASSERT_GT(every.toneTrackingStride, 1);
      CalibrationParams strided = every;
      if (std::getenv("STRIDE")) strided.toneTrackingStride = std::atoi(std::getenv("STRIDE"));
      every.toneTrackingStride = 1;
      const auto a = calibrate(every, rate, m, s.in);
      const auto b = calibrate(strided, rate, m, s.in);
      ASSERT_EQ(a.size(), b.size());
      double out2 = 0.0, diff2 = 0.0, worst = 0.0, err2 = 0.0, worstAt = 0.0;
      core::QualityFlags worstFlags = 0;
      std::size_t n = 0, flagsDiffer = 0, changing = 0;
      for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].index, b[i].index);
        if ((a[i].flags | b[i].flags) & core::kEdge) continue;
        ++n;
        flagsDiffer += a[i].flags != b[i].flags ? 1 : 0;
        changing += (a[i].flags & core::kSpinToneChanging) ? 1 : 0;
        for (int c = 0; c < 3; ++c) {
          const double d = b[i].bNt[c] - a[i].bNt[c];
          out2 += a[i].bNt[c] * a[i].bNt[c];
          diff2 += d * d;
          if (std::abs(d) > worst) {
            worst = std::abs(d);
            worstAt =
                static_cast<double>(a[i].index) / static_cast<double>(core::sampleRateHz(rate));
            worstFlags = a[i].flags | b[i].flags;
          }
          const double e = a[i].bNt[c] - s.waves[static_cast<std::size_t>(a[i].index)][c];
          err2 += e * e;
        }
      }
      ASSERT_GT(n, a.size() / 2);
      const double values = 3.0 * static_cast<double>(n);
      const double outRms = std::sqrt(out2 / values), diffRms = std::sqrt(diff2 / values),
                   errRms = std::sqrt(err2 / values);
      std::printf(
          "%s %-6s stride %d: output rms %.4f nT; stride vs every window: rms %.3g nT (%.3g of the "
          "output rms), max %.3g nT (%.3g, at %.2f s, %s); every window's error vs the waves %.4f "
          "nT rms; flags "
          "differ on %.3f %% of %zu samples (%.1f %% SPIN_TONE_CHANGING)\n",
          core::bitRateName(rate).data(), tanh ? "tanh" : "linear", strided.toneTrackingStride,
          outRms, diffRms, diffRms / outRms, worst, worst / outRms, worstAt,
          core::qualityFlagNames(worstFlags).c_str(), errRms,
          100.0 * static_cast<double>(flagsDiffer) / static_cast<double>(n), n,
          100.0 * static_cast<double>(changing) / static_cast<double>(n));
      EXPECT_GT(changing, 0u) << "the stream must change fast enough to be flagged";
      EXPECT_GT(diffRms, 0.0) << "the stride must change the definition";
      EXPECT_LE(diffRms, 1e-3 * outRms);
      EXPECT_LE(worst, 1e-2 * outRms);
      EXPECT_LE(diffRms, 0.02 * errRms);
      EXPECT_LE(static_cast<double>(flagsDiffer), 0.02 * static_cast<double>(n));
    }
  }
}

}  // namespace
}  // namespace staff::calibration
