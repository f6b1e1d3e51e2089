// Truth recovery (issue 3 acceptance): waves and DC fields passed through the analytic instrument
// model as a continuous-time filter come back from the calibration within 0.5% / 0.5 deg (waves)
// and 0.2% / 0.2 deg (spin-plane DC field).
#include "calibration/ReferenceCalibrator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/StreamingDeconvolver.hpp"

namespace staff::calibration {
namespace {

using testing::makeCalibration;
using testing::makeSignal;
using testing::modelFor;
using testing::SignalSpec;
using testing::Wave;

constexpr double kDeg = 180.0 / std::numbers::pi;

std::vector<CalOutputSample> calibrate(const std::shared_ptr<const Calibration>& cal,
                                       const std::vector<CalInputSample>& in) {
  StreamingDeconvolver d(cal);
  std::vector<CalOutputSample> out;
  d.process(in, out);
  d.flush(out);
  return out;
}

// Amplitude and phase of the sinusoid at f in component c over the outputs without EDGE.
std::pair<double, double> sinusoid(const std::vector<CalOutputSample>& out, int c, double f,
                                   double fs) {
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (const auto& o : out) {
    if (o.flags & core::kEdge) continue;
    const double w = 2 * std::numbers::pi * f * static_cast<double>(o.index) / fs;
    const Eigen::Vector2d basis(std::cos(w),
                                -std::sin(w));  // A cos(wt + p) = A cos p cos - A sin p sin
    a += basis * basis.transpose();
    b += basis * o.bNt[c];
  }
  const Eigen::Vector2d x = a.ldlt().solve(b);
  return {std::hypot(x(0), x(1)), std::atan2(x(1), x(0))};
}

struct WaveError {
  double amplitude;  // relative
  double phaseDeg;
};

WaveError waveError(core::BitRate rate, double f, FitWeights weights, int component = 1) {
  CalibrationParams p = CalibrationParams::caa(rate);
  p.fitWeights = weights;
  const auto model = modelFor(rate);
  const auto cal = makeCalibration(p, rate, model);
  SignalSpec s;
  s.rate = rate;
  s.samples = 8 * p.nkern;
  s.spinPeriodS = rate == core::BitRate::kNbr ? 4.0 : 2.3;
  s.bPerpNt = 100.0;
  const double amp = 2.0, phase = 0.6;
  s.waves = {{component, f, amp, phase}};
  const auto out = calibrate(cal, makeSignal(s, model));
  const auto [a, ph] = sinusoid(out, component, f, static_cast<double>(core::sampleRateHz(rate)));
  double dph = std::remainder(ph - phase, 2 * std::numbers::pi) * kDeg;
  return {a / amp - 1.0, dph};
}

TEST(TruthRecovery, WavesNbr) {
  for (double f : {1.0, 3.0, 6.0}) {
    for (int c = 0; c < 3; ++c) {
      const WaveError e = waveError(core::BitRate::kNbr, f, FitWeights::kWindow, c);
      EXPECT_LT(std::abs(e.amplitude), 0.005) << f << " Hz, component " << c;
      EXPECT_LT(std::abs(e.phaseDeg), 0.5) << f << " Hz, component " << c;
      std::printf("NBR %4.1f Hz comp %d: amplitude %+.5f%%, phase %+.5f deg\n", f, c,
                  100 * e.amplitude, e.phaseDeg);
    }
  }
}

TEST(TruthRecovery, WavesHbr) {
  for (double f : {10.0, 50.0, 120.0}) {
    const WaveError e = waveError(core::BitRate::kHbr, f, FitWeights::kWindow);
    EXPECT_LT(std::abs(e.amplitude), 0.005) << f << " Hz";
    EXPECT_LT(std::abs(e.phaseDeg), 0.5) << f << " Hz";
    std::printf("HBR %5.1f Hz: amplitude %+.5f%%, phase %+.5f deg\n", f, 100 * e.amplitude,
                e.phaseDeg);
  }
}

TEST(TruthRecovery, UniformFitWeightsLeakWavesIntoTheSpinFit) {
  // The paper's literal (unweighted) fit, for the record in docs/calibration.md: the weighted fit
  // is never worse, and better at the low frequencies where the leak is largest.
  for (double f : {1.0, 2.0, 3.0}) {
    const WaveError u = waveError(core::BitRate::kNbr, f, FitWeights::kUniform);
    const WaveError w = waveError(core::BitRate::kNbr, f, FitWeights::kWindow);
    std::printf("NBR %3.1f Hz amplitude error: uniform fit %+.4f%%, window-weighted fit %+.4f%%\n",
                f, 100 * u.amplitude, 100 * w.amplitude);
    EXPECT_LE(std::abs(w.amplitude), std::abs(u.amplitude) + 1e-4);
  }
  for (double f : {10.0, 20.0}) {
    const WaveError u = waveError(core::BitRate::kHbr, f, FitWeights::kUniform);
    const WaveError w = waveError(core::BitRate::kHbr, f, FitWeights::kWindow);
    std::printf("HBR %4.1f Hz amplitude error: uniform fit %+.4f%%, window-weighted fit %+.4f%%\n",
                f, 100 * u.amplitude, 100 * w.amplitude);
    EXPECT_LE(std::abs(w.amplitude), std::abs(u.amplitude) + 1e-4);
  }
}

TEST(TruthRecovery, SpinPlaneDcField) {
  for (auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const CalibrationParams p = CalibrationParams::caa(rate);
    const auto model = modelFor(rate);
    const auto cal = makeCalibration(p, rate, model);
    for (double bPerp : {5.0, 50.0, 500.0}) {
      for (double angle : {-2.5, 0.0, 1.2}) {
        SignalSpec s;
        s.rate = rate;
        s.samples = 5 * p.nkern;
        s.spinPeriodS = rate == core::BitRate::kNbr ? 4.0 : 2.3;
        s.bPerpNt = bPerp;
        s.bPerpAngleRad = angle;
        s.waves = {{1, rate == core::BitRate::kNbr ? 2.0 : 20.0, 0.2 * bPerp, 0.0},
                   {2, rate == core::BitRate::kNbr ? 1.3 : 7.0, 0.1 * bPerp, 1.0}};
        const auto out = calibrate(cal, makeSignal(s, model));
        double worstMag = 0, worstPhase = 0;
        for (const auto& o : out) {
          if (o.flags & (core::kEdge | core::kNoSpinFit)) continue;
          // DSS x, y = SCS y, z; despin with psi = phi + 45 deg (ICD 9 defaults).
          const auto dc = o.dcScsNt();
          const double psi = o.fitPhaseRad + std::numbers::pi / 4;
          const double bx = std::cos(psi) * dc[1] - std::sin(psi) * dc[2];
          const double by = std::sin(psi) * dc[1] + std::cos(psi) * dc[2];
          worstMag = std::max(worstMag, std::abs(std::hypot(bx, by) / bPerp - 1.0));
          worstPhase = std::max(
              worstPhase,
              std::abs(std::remainder(std::atan2(by, bx) - angle, 2 * std::numbers::pi)) * kDeg);
        }
        EXPECT_LT(worstMag, 0.002) << core::bitRateName(rate) << " " << bPerp << " nT";
        EXPECT_LT(worstPhase, 0.2) << core::bitRateName(rate) << " " << bPerp << " nT";
        if (angle == 0.0)
          std::printf("%s B_perp %5.1f nT: worst magnitude %.2e, worst phase %.2e deg\n",
                      std::string(core::bitRateName(rate)).c_str(), bPerp, worstMag, worstPhase);
      }
    }
  }
}

// issue 15: the staff preset on waves per SCS axis with Cluster's 4 s spin and a 100 nT spin tone:
// every wave far enough from the spin frequency for the window's spin fit to separate it (HBR
// from 1 Hz, NBR from 0.07 Hz of the spin frequency) within the kernel figures, 0.1 % and 0.1 deg;
// HBR from 0.5 to 1 Hz within 0.6 % (0.5 % at 0.5 Hz). Nearer the spin frequency the fit takes part
// of the wave whatever the kernel (docs/calibration.md 9).
// STAFF_FIT_WINDOW_SWEEP=1 (or nbr, hbr) prints the measurement that chose the fit window per rate
// instead (STAFF_FIT_WINDOW_SWEEP_OFF=1: also without tone tracking; STAFF_FIT_WINDOW_SWEEP_BETAS=
// 6.5,7: only Kaiser windows of these beta).
struct Band {
  double lo, hi;
};

// Worst amplitude and phase error over 12 log-spaced waves in [lo, hi] on SCS x and y.
WaveError worstInBand(const std::shared_ptr<const Calibration>& cal, core::BitRate rate, Band b) {
  WaveError worst{0.0, 0.0};
  const double fs = static_cast<double>(core::sampleRateHz(rate));
  for (int k = 0; k < 12; ++k) {
    const double f = b.lo * std::pow(b.hi / b.lo, (k + 0.5) / 12.0);
    SignalSpec s;
    s.rate = rate;
    s.samples = 8 * cal->params().nkern;
    s.spinPeriodS = 4.0;
    s.bPerpNt = 100.0;
    s.waves = {{1, f, 2.0, 0.6 + k}, {0, 1.013 * f, 2.0, 0.1 + k}};
    const auto out = calibrate(cal, makeSignal(s, modelFor(rate)));
    for (int c : {0, 1}) {
      const double fc = c == 1 ? f : 1.013 * f, phase = c == 1 ? 0.6 + k : 0.1 + k;
      const auto [a, ph] = sinusoid(out, c, fc, fs);
      worst.amplitude = std::max(worst.amplitude, std::abs(a / 2.0 - 1.0));
      worst.phaseDeg = std::max(worst.phaseDeg,
                                std::abs(std::remainder(ph - phase, 2 * std::numbers::pi)) * kDeg);
    }
  }
  return worst;
}

// Worst amplitude and phase error of one wave at f on SCS x and on y (the spin-plane and the axial
// sensor, each fitted on its own).
WaveError errorAt(const std::shared_ptr<const Calibration>& cal, core::BitRate rate, double f,
                  double bPerpNt = 100.0) {
  SignalSpec s;
  s.rate = rate;
  s.samples = 8 * cal->params().nkern;
  s.spinPeriodS = 4.0;
  s.bPerpNt = bPerpNt;
  s.waves = {{0, f, 2.0, 0.3}, {1, f, 2.0, 1.1}};
  const auto out = calibrate(cal, makeSignal(s, modelFor(rate)));
  WaveError worst{0.0, 0.0};
  for (int c : {0, 1}) {
    const auto [a, ph] = sinusoid(out, c, f, static_cast<double>(core::sampleRateHz(rate)));
    worst.amplitude = std::max(worst.amplitude, std::abs(a / 2.0 - 1.0));
    worst.phaseDeg =
        std::max(worst.phaseDeg,
                 std::abs(std::remainder(ph - (c == 0 ? 0.3 : 1.1), 2 * std::numbers::pi)) * kDeg);
  }
  return worst;
}

TEST(TruthRecovery, StaffWavesAwayFromTheSpinFrequency) {
  const char* sweepEnv = std::getenv("STAFF_FIT_WINDOW_SWEEP");
  const bool sweep = sweepEnv != nullptr;
  for (auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const bool hbr = rate == core::BitRate::kHbr;
    if (sweep && std::string(sweepEnv) != "1" && std::string(sweepEnv) != (hbr ? "hbr" : "nbr"))
      continue;
    // Bands from 2 / T of the spin frequency (0.25 Hz) outwards, T the window (9.1 s HBR, 41 s
    // NBR): nearer, no fit of the window's length can tell the wave from the spin tone.
    const std::vector<Band> bands =
        hbr ? std::vector<Band>{{0.5, 0.75}, {0.75, 1.0}, {1.0, 3.0}, {3.0, 30.0}, {30.0, 200.0}}
            : std::vector<Band>{{0.2, 0.2}, {0.3, 0.5}, {0.5, 1.0}, {1.0, 10.0}};
    struct Variant {
      std::string name;
      FitWindowKind kind;
      double widthS;
      double beta;
      ToneTracking tracking;
    };
    const FitWindow preset = CalibrationParams::staff(rate).fitWindow;
    std::vector<Variant> variants{
        {"staff default", preset.kind, preset.widthS, preset.kaiserBeta, ToneTracking::kSlope}};
    if (sweep) {
      variants.clear();
      for (auto tracking : {ToneTracking::kSlope, ToneTracking::kOff}) {
        if (tracking == ToneTracking::kOff && std::getenv("STAFF_FIT_WINDOW_SWEEP_OFF") == nullptr)
          continue;
        variants.push_back({"kernel window", FitWindowKind::kKernelWindow, 0.0, 0.0, tracking});
        for (double sigma : {2.5}) {
          variants.push_back({"gaussian " + std::to_string(sigma).substr(0, 3) + " s",
                              FitWindowKind::kGaussian, sigma, 0.0, tracking});
        }
        variants.push_back({"hann", FitWindowKind::kHann, 0.0, 0.0, tracking});
        variants.push_back({"blackman", FitWindowKind::kBlackman, 0.0, 0.0, tracking});
        std::vector<double> betas{5.5, 6.0, 6.5, 7.0, 7.5, 8.0};
        if (const char* b =
                std::getenv("STAFF_FIT_WINDOW_SWEEP_BETAS")) {  // "6.75,7.25": these only
          betas.clear();
          for (const char* s = b; *s;) {
            char* end = nullptr;
            betas.push_back(std::strtod(s, &end));
            s = *end == ',' ? end + 1 : end;
          }
          variants.clear();
        }
        for (double beta : betas)
          variants.push_back({"kaiser " + std::to_string(beta).substr(0, 4), FitWindowKind::kKaiser,
                              0.0, beta, tracking});
      }
    }
    for (const Variant& v : variants) {
      CalibrationParams p = CalibrationParams::staff(rate);
      p.fitWindow.kind = v.kind;
      p.fitWindow.widthS = v.widthS;
      p.fitWindow.kaiserBeta = v.beta;
      p.toneTracking = v.tracking;
      const auto cal = makeCalibration(p, rate, modelFor(rate));
      std::printf("%s %-15s tracking %-5s:", hbr ? "HBR" : "NBR", v.name.c_str(),
                  v.tracking == ToneTracking::kSlope ? "slope" : "off");
      for (const Band& b : bands) {
        const WaveError e = worstInBand(cal, rate, b);
        std::printf("  %g-%g Hz %.3f%% %.3f deg", b.lo, b.hi, 100 * e.amplitude, e.phaseDeg);
        if (!sweep && b.lo >= (hbr ? 1.0 : 0.5)) {
          EXPECT_LE(e.amplitude, 1e-3) << b.lo << "-" << b.hi << " Hz";
          EXPECT_LE(e.phaseDeg, 0.1) << b.lo << "-" << b.hi << " Hz";
        }
        if (!sweep && hbr &&
            b.lo < 1.0) {  // between the pass band's start and 1 Hz: measured 0.56 %
          EXPECT_LE(e.amplitude, 6e-3) << b.lo << "-" << b.hi << " Hz";
          EXPECT_LE(e.phaseDeg, 0.5) << b.lo << "-" << b.hi << " Hz";
        }
      }
      std::printf("\n");
      if (!sweep) {
        // The acceptance's point at HBR (0.5 Hz: 0.5 %, 0.5 deg), and at NBR the nearest wave to
        // the spin frequency the Blackman fit separates to 0.1 % (0.07 Hz from it).
        const double f = hbr ? 0.5 : 0.32;
        const WaveError e = errorAt(cal, rate, f);
        std::printf("%s %g Hz: %.3f%% %.3f deg\n", hbr ? "HBR" : "NBR", f, 100 * e.amplitude,
                    e.phaseDeg);
        EXPECT_LE(e.amplitude, hbr ? 5e-3 : 1e-3);
        EXPECT_LE(e.phaseDeg, hbr ? 0.5 : 0.1);
        continue;
      }
      // Single waves at a distance d from the spin frequency (2 / T: 0.049 Hz NBR, 0.22 Hz HBR).
      std::printf("%s %-15s near the spin:", hbr ? "HBR" : "NBR", v.name.c_str());
      const std::vector<double> offsets =
          hbr ? std::vector<double>{0.25, 0.3, 0.35, 0.4, 0.5, 0.75}
              : std::vector<double>{-0.1, -0.07, -0.06, -0.05, 0.05, 0.055,
                                    0.06, 0.07,  0.08,  0.1,   0.15, 0.25};
      for (double d : offsets)
        std::printf("  %+.3f %.3f%%", d, 100 * errorAt(cal, rate, 0.25 + d).amplitude);
      std::printf("\n");
    }
  }
}

// issue 15: the staff preset on single waves near the spin frequency (Cluster's 4 s spin, 0.25 Hz;
// 100 nT spin tone; the wave on SCS x and y): NBR 0.2, 0.22, 0.28 and 0.3 Hz (0.05 and 0.03 Hz from
// it) and, at HBR, whose band starts at 0.5 Hz, the lines nearest it there (0.5, 0.52, 0.55 Hz:
// 0.25-0.3 Hz from it). Bounds: 0.5 % / 0.5 deg below 0.3 Hz (NBR) and 1 Hz (HBR), 0.1 % / 0.1
// deg from there. At NBR the fit span (80 s Kaiser comb, 121 s of effective fit weight) separates
// the wave from the tone; without it (the 41 s window alone) the fit took 8 % of the 0.2 and
// 0.3 Hz waves and 48 % of 0.22 Hz. STAFF_FIT_SPAN_SWEEP=1 prints the measurement that chose the
// span (waves at 0.25 Hz + d for spans, steps and betas; STAFF_FIT_SPAN_SWEEP_SPANS=60,80 for
// chosen spans).
TEST(TruthRecovery, StaffWavesNearTheSpinFrequency) {
  if (const char* sweep = std::getenv("STAFF_FIT_SPAN_SWEEP")) {
    (void)sweep;
    std::vector<double> spans{0.0, 60.0, 70.0, 80.0, 100.0};
    if (const char* e = std::getenv("STAFF_FIT_SPAN_SWEEP_SPANS")) {
      spans.clear();
      for (const char* q = e; *q;) {
        char* end = nullptr;
        spans.push_back(std::strtod(q, &end));
        q = *end == ',' ? end + 1 : end;
      }
    }
    const auto rate = core::BitRate::kNbr;
    const std::vector<double> offsets{-0.06, -0.05, -0.04, -0.035, -0.03, -0.025,
                                      -0.02, 0.02,  0.025, 0.03,   0.035, 0.04,
                                      0.05,  0.06,  0.08,  0.1,    0.25,  0.5};
    // Which part: the kernel alone (no fit, no spin tone in the signal), the fit window alone (no
    // span, no tracking), with the tracking (the staff preset before the span), and the span
    // without the tracking.
    struct Part {
      const char* name;
      FitModel fit;
      double span;
      ToneTracking tracking;
      double bPerpNt;
    };
    for (const Part& part :
         {Part{"kernel alone, no tone", FitModel::kNone, 0.0, ToneTracking::kOff, 0.0},
          Part{"window fit, no tracking", FitModel::kSpinTone, 0.0, ToneTracking::kOff, 100.0},
          Part{"window fit, tracking", FitModel::kSpinTone, 0.0, ToneTracking::kSlope, 100.0},
          Part{"span 80 s, no tracking", FitModel::kSpinTone, 80.0, ToneTracking::kOff, 100.0}}) {
      CalibrationParams p = CalibrationParams::staff(rate);
      p.fit = part.fit;
      p.fitSpan.spanS = part.span;
      p.toneTracking = part.tracking;
      if (part.tracking == ToneTracking::kOff) p.toneChangeFlagNt = 0.0;
      const auto cal = makeCalibration(p, rate, modelFor(rate));
      std::printf("NBR %-24s:", part.name);
      for (double d : offsets) {
        const WaveError e = errorAt(cal, rate, 0.25 + d, part.bPerpNt);
        std::printf("  %+.3f %.3f%% %.3f deg", d, 100 * e.amplitude, e.phaseDeg);
      }
      std::printf("\n");
    }
    for (double span : spans) {
      for (double beta :
           span == 0.0 ? std::vector<double>{0.0} : std::vector<double>{6.0, 7.0, 8.0}) {
        CalibrationParams p = CalibrationParams::staff(rate);
        p.fitSpan.spanS = span;
        p.fitSpan.kaiserBeta = beta;
        const auto cal = makeCalibration(p, rate, modelFor(rate));
        std::printf("NBR span %5.1f s beta %.1f (latency %.1f s):", span, beta,
                    cal->latencySamples() / 25.0);
        for (double d : offsets) {
          const WaveError e = errorAt(cal, rate, 0.25 + d);
          std::printf("  %+.3f %.3f%% %.3f deg", d, 100 * e.amplitude, e.phaseDeg);
        }
        std::printf("\n");
      }
    }
    return;
  }
  struct Point {
    core::BitRate rate;
    double hz, amplitude, phaseDeg;  // bounds
  };
  const Point points[] = {
      {core::BitRate::kNbr, 0.20, 5e-3, 0.5}, {core::BitRate::kNbr, 0.22, 5e-3, 0.5},
      {core::BitRate::kNbr, 0.28, 5e-3, 0.5}, {core::BitRate::kNbr, 0.30, 1e-3, 0.1},
      {core::BitRate::kHbr, 0.50, 5e-3, 0.5}, {core::BitRate::kHbr, 0.52, 5e-3, 0.5},
      {core::BitRate::kHbr, 0.55, 5e-3, 0.5}};
  for (auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const auto cal = makeCalibration(CalibrationParams::staff(rate), rate, modelFor(rate));
    for (const Point& pt : points) {
      if (pt.rate != rate) continue;
      const WaveError e = errorAt(cal, rate, pt.hz);
      std::printf("%s %.2f Hz (%.2f Hz from the spin): %.3f%% %.3f deg\n",
                  rate == core::BitRate::kHbr ? "HBR" : "NBR", pt.hz, std::abs(pt.hz - 0.25),
                  100 * e.amplitude, e.phaseDeg);
      EXPECT_LE(e.amplitude, pt.amplitude) << pt.hz << " Hz";
      EXPECT_LE(e.phaseDeg, pt.phaseDeg) << pt.hz << " Hz";
    }
  }
}

TEST(ReferenceCalibrator, EveryInputSampleHasAnOutput) {
  const auto model = modelFor(core::BitRate::kNbr);
  const auto cal =
      makeCalibration(CalibrationParams::caa(core::BitRate::kNbr), core::BitRate::kNbr, model);
  SignalSpec s;
  s.samples = 2049;
  const auto out = ReferenceCalibrator(*cal).calibrate(makeSignal(s, model));
  ASSERT_EQ(out.size(), 2049u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].index, static_cast<std::int64_t>(i));
    // EDGE exactly where the window leaves the segment: the first and last ~Nkern/2 samples.
    const bool edge = (out[i].flags & core::kEdge) != 0;
    const std::int64_t s0 = static_cast<std::int64_t>(i / 2) * 2 - cal->params().firstKept();
    EXPECT_EQ(edge, s0 < 0 || s0 + 1024 > 2049) << i;
  }
}

}  // namespace
}  // namespace staff::calibration
