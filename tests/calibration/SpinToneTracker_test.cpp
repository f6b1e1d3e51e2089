// The tone tracking's stride (CalibrationParams::toneTrackingStride, docs/calibration.md 10): the
// staff preset evaluates the tracking every M windows and extrapolates between. Against the
// tracking of every window (M = 1, the definition of before) on a stream whose spin-plane field
// changes fast (1000 nT in 40 s, once smooth and once a ramp with corners, under waves and noise),
// the outputs differ by a small fraction of the output rms and of the error both definitions leave
// against the truth, and the flags move only near where a window's flag changes.
#include "calibration/SpinToneTracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <span>
#include <utility>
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

struct Difference {
  double outRms = 0.0;                          // of the every-window output, nT
  double errRms = 0.0;                          // of the every-window output against the waves, nT
  double diffRms = 0.0;                         // stride minus every window, nT
  double worst = 0.0;                           // its largest, nT
  double worstAt = 0.0;                         // where, s
  double toneWorst = 0.0;                       // largest |tone difference| / |tone|
  double toneWorstAt = 0.0, toneWorstNt = 0.0;  // where, s, and that difference, nT
  double flagsDiffer = 0.0, changing = 0.0;     // fractions of the samples
};

// Over the samples without EDGE (in either output).
Difference compare(const std::vector<CalOutputSample>& a, const std::vector<CalOutputSample>& b,
                   const Stream& s, double fs) {
  Difference r;
  double out2 = 0.0, diff2 = 0.0, err2 = 0.0;
  std::size_t n = 0, flagsDiffer = 0, changing = 0;
  EXPECT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    EXPECT_EQ(a[i].index, b[i].index);
    if ((a[i].flags | b[i].flags) & core::kEdge) continue;
    ++n;
    flagsDiffer += a[i].flags != b[i].flags ? 1 : 0;
    changing += (a[i].flags & core::kSpinToneChanging) ? 1 : 0;
    for (int c = 0; c < 3; ++c) {
      const double d = b[i].bNt[c] - a[i].bNt[c];
      out2 += a[i].bNt[c] * a[i].bNt[c];
      diff2 += d * d;
      if (std::abs(d) > r.worst) {
        r.worst = std::abs(d);
        r.worstAt = static_cast<double>(a[i].index) / fs;
      }
      const double e = a[i].bNt[c] - s.waves[static_cast<std::size_t>(a[i].index)][c];
      err2 += e * e;
      const auto ta = a[i].toneNt[c], tb = b[i].toneNt[c];
      EXPECT_EQ(std::isnan(ta.real()), std::isnan(tb.real())) << "tone known in both, " << i;
      if (c > 0 && !std::isnan(ta.real()) && std::abs(tb - ta) / std::abs(ta) > r.toneWorst) {
        r.toneWorst = std::abs(tb - ta) / std::abs(ta);
        r.toneWorstAt = static_cast<double>(a[i].index) / fs;
        r.toneWorstNt = std::abs(tb - ta);
      }
    }
  }
  EXPECT_GT(n, a.size() / 2);
  const double values = 3.0 * static_cast<double>(n);
  r.outRms = std::sqrt(out2 / values);
  r.diffRms = std::sqrt(diff2 / values);
  r.errRms = std::sqrt(err2 / values);
  r.flagsDiffer = static_cast<double>(flagsDiffer) / static_cast<double>(n);
  r.changing = static_cast<double>(changing) / static_cast<double>(n);
  return r;
}

// The staff preset's stride (HBR 16 windows, NBR 8) against the tracking of every window (M = 1,
// the definition before the stride), per rate, on a quiet stream and through a change of 1000 nT
// in 40 s (tanh, peak 50 nT/s; linear at 25 nT/s with corners), over the samples without EDGE.
// Bounds (measured, 2026-12-18, in brackets):
// - quiet: rms difference <= 2.5e-4 of the output rms (HBR 1.1e-4: the waves' leakage into the
//   spin fit, sampled by the updates; stride 32 gives 3.2e-4 and moves the 1-3 Hz figure of
//   TruthRecovery.StaffWavesAwayFromTheSpinFrequency from 0.061 % to 0.098 %; NBR 1.5e-7), at
//   worst <= 0.01 of it (4.1e-3, where the tracking starts), the tone <= 0.1 nT (0.022 nT);
// - changes: rms <= 0.01 of the output rms (2.0e-4 to 4.7e-3) and <= 0.01 of the error that the
//   tracking of every window leaves against the waves through the same change (7e-4 to 4.9e-3:
//   it moves the figures of docs/calibration.md 10 by less than 1 %), at worst <= 0.1 of the output
//   rms (0.004 to 0.063, in SPIN_TONE_CHANGING samples), the tone (DC field) by <= 1 nT, 1e-3 of
//   the change (0.025 to 0.64 nT);
// - the flags differ on <= 1 % of the samples (0.03 to 0.36 %: SPIN_TONE_CHANGING is held for M
//   windows).
// STAFF_STRIDE_SWEEP=1 also prints strides 2 to 64 (docs/calibration.md 10 quotes them).
TEST(SpinToneTracker, StrideStaysCloseToTheTrackingOfEveryWindow) {
  struct Shape {
    const char* name;
    bool change, tanh;
  };
  const Shape shapes[] = {{"quiet", false, true}, {"tanh", true, true}, {"linear", true, false}};
  for (const auto rate : {core::BitRate::kHbr, core::BitRate::kNbr}) {
    const bool hbr = rate == core::BitRate::kHbr;
    const double fs = static_cast<double>(core::sampleRateHz(rate));
    const auto m = modelFor(rate);
    CalibrationParams every = CalibrationParams::staff(rate);
    const int preset = every.toneTrackingStride;
    ASSERT_EQ(preset, staffToneTrackingStride(rate));
    ASSERT_GT(preset, 1);
    every.toneTrackingStride = 1;
    std::vector<int> strides = {preset};
    if (std::getenv("STAFF_STRIDE_SWEEP") != nullptr) strides = {2, 4, 8, 16, 32, 64};
    for (const Shape& shape : shapes) {
      // The change starts after the NBR fit span's EDGE (60.4 s) and a quiet stretch.
      const Change change{shape.tanh, shape.change ? (hbr ? 30.0 : 140.0) : 1e9};
      const Stream s = makeStream(rate, m, change, hbr ? 90.0 : 320.0);
      const auto a = calibrate(every, rate, m, s.in);
      for (const int stride : strides) {
        CalibrationParams strided = every;
        strided.toneTrackingStride = stride;
        const auto b = calibrate(strided, rate, m, s.in);
        const Difference d = compare(a, b, s, fs);
        std::printf(
            "%s %-6s stride %2d (%.3f s): output rms %.4f nT; stride - every window: rms %.3g nT "
            "(%.3g of the output rms, %.3g of every window's error %.4f nT vs the waves), max %.3g "
            "nT (%.3g of the output rms) at %.2f s; tone %.3g of itself at most (%.3g nT at %.2f "
            "s); flags differ on "
            "%.3f %% (%.1f %% SPIN_TONE_CHANGING)\n",
            hbr ? "HBR" : "NBR", shape.name, stride, stride * every.nshift / fs, d.outRms,
            d.diffRms, d.diffRms / d.outRms, d.diffRms / d.errRms, d.errRms, d.worst,
            d.worst / d.outRms, d.worstAt, d.toneWorst, d.toneWorstNt, d.toneWorstAt,
            100.0 * d.flagsDiffer, 100.0 * d.changing);
        if (stride != preset) continue;
        EXPECT_LE(d.flagsDiffer, 0.01) << shape.name;
        if (!shape.change) {
          EXPECT_EQ(d.changing, 0.0) << "quiet";
          EXPECT_LE(d.diffRms, 2.5e-4 * d.outRms) << "quiet";
          EXPECT_LE(d.worst, 0.01 * d.outRms) << "quiet";
          EXPECT_LE(d.toneWorstNt, 0.1) << "quiet";
          continue;
        }
        EXPECT_GT(d.changing, 0.05) << "the change must be fast enough to be flagged";
        EXPECT_GT(d.diffRms, 0.0) << "the stride must change the definition";
        EXPECT_LE(d.diffRms, 0.01 * d.outRms) << shape.name;
        EXPECT_LE(d.diffRms, 0.01 * d.errRms) << shape.name;
        EXPECT_LE(d.worst, 0.1 * d.outRms) << shape.name;
        EXPECT_LE(d.toneWorstNt, 1.0) << shape.name;
      }
    }
  }
}

// The stride's updates on the grid anchored in time (setFirstSampleNumber): a run that starts S
// samples later in the same stream (a day file of reprocess-day.sh) gives the samples of a run over
// the whole stream, once its own EDGE and two updates have passed, up to the FFT's rounding (its
// blocks start elsewhere); anchored 2 samples off (one window) it differs at the stride's level.
TEST(SpinToneTracker, StrideUpdatesOnTheTimeGridWhereverTheRunStarts) {
  for (const auto rate : {core::BitRate::kHbr, core::BitRate::kNbr}) {
    const bool hbr = rate == core::BitRate::kHbr;
    const auto m = modelFor(rate);
    const CalibrationParams p = CalibrationParams::staff(rate);
    ASSERT_GT(p.toneTrackingStride, 1);
    const auto cal = makeCalibration(p, rate, m);
    const Stream s = makeStream(rate, m, Change{true, hbr ? 30.0 : 140.0}, hbr ? 90.0 : 320.0);
    const std::int64_t n0 = 987654321;  // the whole run's first sample number since J2000
    // A later start: an even number of samples (Nshift 2: the same windows) that is not a
    // multiple of the stride's M Nshift samples.
    const std::int64_t later = 2 * (5 * p.toneTrackingStride + 3) + (hbr ? 4000 : 1000);
    const auto run = [&](std::int64_t from, std::int64_t number) {
      StreamingDeconvolver d(cal);
      d.setFirstSampleNumber(number);
      std::vector<CalOutputSample> out;
      d.process(std::span<const CalInputSample>(s.in).subspan(static_cast<std::size_t>(from)), out);
      d.flush(out);
      return out;
    };
    const auto whole = run(0, n0);
    ASSERT_EQ(whole.size(), s.in.size());
    const auto compareLater = [&](std::int64_t number) {
      const auto part = run(later, number);
      double rms = 0.0, worst = 0.0;
      std::size_t compared = 0, flagsDiffer = 0;
      // From the later run's first samples without EDGE, plus two spin periods (the tracking's
      // history) and two updates.
      std::size_t from = 0;
      while (from < part.size() && (part[from].flags & core::kEdge) != 0) ++from;
      from += static_cast<std::size_t>(2 * 4.0 * cal->sampleRateHz()) +
              static_cast<std::size_t>(2 * p.toneTrackingStride * p.nshift);
      for (std::size_t i = from; i < part.size(); ++i) {
        const CalOutputSample& a = whole[i + static_cast<std::size_t>(later)];
        const CalOutputSample& b = part[i];
        if ((a.flags | b.flags) & core::kEdge) continue;
        ++compared;
        flagsDiffer += a.flags != b.flags;
        for (int c = 0; c < 3; ++c) {
          rms += a.bNt[c] * a.bNt[c];
          worst = std::max(worst, std::abs(a.bNt[c] - b.bNt[c]));
          worst = std::max(worst, std::abs(a.toneNt[c] - b.toneNt[c]));
        }
      }
      EXPECT_GT(compared, part.size() / 2);
      return std::pair{worst / std::sqrt(rms / (3.0 * static_cast<double>(compared))), flagsDiffer};
    };
    const auto [same, sameFlags] = compareLater(n0 + later);
    EXPECT_LE(same, 1e-10) << (hbr ? "HBR" : "NBR") << ": the same grid";
    EXPECT_EQ(sameFlags, 0u) << (hbr ? "HBR" : "NBR");
    const auto [off, offFlags] = compareLater(n0 + later + 2);
    EXPECT_GT(off, 1e-6) << (hbr ? "HBR" : "NBR") << ": a grid one window off must differ";
    std::printf(
        "%s: later start on the same grid: largest difference %.3g of the output rms; one "
        "window off: %.3g (flags differ on %zu samples)\n",
        hbr ? "HBR" : "NBR", same, off, offFlags);
  }
}

}  // namespace
}  // namespace staff::calibration
