// Tests of pipeline/GseHighPass (the optional high-pass before GSE, paper 5.7) on its own and
// through the pipeline: zero phase, the documented response, DC removed exactly, NaN kept local,
// every sample out once with the edge flag on the first and last D of each segment.
#include "pipeline/GseHighPass.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "frames/AttitudeHistory.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "pipeline/PipelineTestSupport.hpp"
#include "pipeline/SpacecraftPipeline.hpp"

namespace staff::pipeline {
namespace {

constexpr double kPi = std::numbers::pi;

// Runs a sinusoid of frequency f through the filter and returns the complex gain of the delayed
// output on the steady part.
std::complex<double> measuredGain(LinearPhaseHighPass& hp, double f, double fs) {
  const int n = 40 * hp.boxcarLength() + 20000;
  std::complex<double> acc = 0.0;
  int count = 0;
  for (int k = 0; k < n; ++k) {
    const double x = std::cos(2 * kPi * f * k / fs);
    const Eigen::Vector3d y = hp.push(Eigen::Vector3d(x, 2 * x, -x));
    const int centre = k - hp.delay();  // y belongs to this input sample
    if (k < 4 * hp.delay() + 10) continue;
    acc += y.x() * std::exp(std::complex<double>(0.0, -2 * kPi * f * centre / fs));
    ++count;
    EXPECT_NEAR(y.y(), 2 * y.x(), 1e-12);
  }
  return 2.0 * acc / static_cast<double>(count);
}

TEST(LinearPhaseHighPass, CutoffNearTheRequestAndMinus3dBThere) {
  for (const double fs : {25.0, 450.0}) {
    LinearPhaseHighPass hp(0.6, fs);
    EXPECT_EQ(hp.boxcarLength() % 2, 1);
    EXPECT_EQ(hp.delay(), LinearPhaseHighPass::kStages * (hp.boxcarLength() - 1) / 2);
    EXPECT_NEAR(hp.cutoffHz(), 0.6, 0.05) << fs;
    EXPECT_NEAR(hp.response(hp.cutoffHz()), 1.0 / std::numbers::sqrt2, 1e-9);
    std::printf(
        "fs %.0f Hz: M %d, delay %d samples (%.3f s), -3 dB at %.4f Hz, |H| at 1 Hz %.4f, 2 Hz "
        "%.5f, 6 Hz %.6f\n",
        fs, hp.boxcarLength(), hp.delay(), hp.delay() / fs, hp.cutoffHz(), hp.response(1.0),
        hp.response(2.0), hp.response(6.0));
  }
}

TEST(LinearPhaseHighPass, ZeroPhaseAndTheDocumentedResponse) {
  const double fs = 25.0;
  for (const double f : {0.3, 0.6, 1.0, 2.0, 6.0, 11.0}) {
    LinearPhaseHighPass hp(0.6, fs);
    const std::complex<double> g = measuredGain(hp, f, fs);
    EXPECT_NEAR(std::abs(g), hp.response(f), 2e-3) << f;            // the leakage of a finite fit
    EXPECT_NEAR(std::arg(g) * 180 / kPi, 0.0, 0.05) << f << " Hz";  // linear phase, delay removed
  }
  // Pass band: at and above 2 Hz the amplitude stays within 0.25% (side lobes of the boxcar^4).
  LinearPhaseHighPass hp(0.6, fs);
  for (double f = 2.0; f < 12.5; f += 0.01) EXPECT_NEAR(hp.response(f), 1.0, 2.5e-3) << f;
}

TEST(LinearPhaseHighPass, RemovesDcExactlyAndKeepsNanLocal) {
  LinearPhaseHighPass hp(0.6, 25.0);
  const int d = hp.delay();
  std::vector<Eigen::Vector3d> ys;
  for (int k = 0; k < 20 * d; ++k) {
    Eigen::Vector3d x(17.5, -3.25, 1e4);
    if (k == 10 * d) x.setConstant(std::nan(""));
    ys.push_back(hp.push(x));
  }
  int nans = 0;
  for (std::size_t k = 0; k < ys.size(); ++k) {
    if (!ys[k].allFinite()) {
      ++nans;
      // The NaN at input 10 d reaches the outputs whose window [c - D, c + D] holds it.
      const int centre = static_cast<int>(k) - d;
      EXPECT_LE(std::abs(centre - 10 * d), d);
      continue;
    }
    EXPECT_LT(ys[k].cwiseAbs().maxCoeff(), 1e-9)
        << k;  // a constant is removed, the primed start included
  }
  EXPECT_EQ(nans, 2 * d + 1);
}

std::vector<CalibratedSample> run(const testing::StreamSpec& spec, const PipelineConfig& pc,
                                  std::size_t& expected) {
  testing::PipelineRun r = testing::runPipeline(spec, pc);
  expected = r.expectedSamples;
  return std::move(r.out.samples);
}

TEST(GseHighPassInPipeline, WaveKeptSlowFieldRemovedEverySampleOnce) {
  PipelineConfig off, on;
  on.gseHighPassHz = 0.6;
  testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 200.0, 0.0}, {core::BitRate::kHbr, 40.0, 0.0}};
  // A 6 Hz wave and a 0.1 Hz field along the spin axis (SR2 Z): the component paper 5.7 is about.
  spec.tones = {{Eigen::Vector3cd(std::complex<double>(1, 0), std::complex<double>(0, 1),
                                  std::complex<double>(0.5, 0)),
                 6.0},
                {Eigen::Vector3cd(std::complex<double>(0, 0), std::complex<double>(0, 0),
                                  std::complex<double>(3, 0)),
                 0.1},
                {Eigen::Vector3cd(std::complex<double>(20, 0), std::complex<double>(-5, 0),
                                  std::complex<double>(0, 0)),
                 0.0}};
  std::size_t expected = 0;
  const auto a = run(spec, off, expected);
  const auto b = run(spec, on, expected);
  ASSERT_EQ(a.size(), expected);
  ASSERT_EQ(b.size(), expected);
  const LinearPhaseHighPass nbr(0.6, 25.0), hbr(0.6, 450.0);
  std::size_t edges = 0, compared = 0;
  double worstRel = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    ASSERT_EQ(b[i].sampleIndex, i);
    // SR2 and the DC field are untouched; only GSE is filtered.
    for (int c = 0; c < 3; ++c) {
      if (std::isfinite(a[i].bSr2.v(c))) {
        EXPECT_NEAR(a[i].bSr2.v(c), b[i].bSr2.v(c),
                    1e-12 * std::max(1.0, std::abs(a[i].bSr2.v(c))));  // FFTW plans may differ
      }
    }
    EXPECT_EQ(a[i].flags, b[i].flags & ~core::kGseHighPassEdge);
    edges += (b[i].flags & core::kGseHighPassEdge) ? 1 : 0;
  }
  EXPECT_EQ(edges, static_cast<std::size_t>(2 * nbr.delay() + 2 * hbr.delay()));
  // GSE with and without the filter, through the same rotation; on the NBR segment: the 0.1 Hz Z
  // field is attenuated to |H(0.1)|, the 6 Hz wave kept.
  auto fit = [&](const std::vector<CalibratedSample>& s, double f, int comp, bool sr2FromGse) {
    Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    for (const auto& x : s) {
      if (x.rate != core::BitRate::kNbr ||
          (x.flags & (core::kEdge | core::kNoSpinFit | core::kNoSpinModel | core::kAttitudeMissing |
                      core::kGseHighPassEdge)))
        continue;
      const double v = sr2FromGse ? x.bGse.v(comp) : x.bSr2.v(comp);
      if (!std::isfinite(v)) continue;
      const double w = 2 * kPi * f * static_cast<double>(x.time - spec.t0) * 1e-9;
      const Eigen::Vector2d basis(std::cos(w), -std::sin(w));
      m += basis * basis.transpose();
      r += basis * v;
      ++compared;
    }
    const Eigen::Vector2d c = m.ldlt().solve(r);
    return std::complex<double>(c(0), c(1));
  };
  for (int comp = 0; comp < 3; ++comp) {
    const auto g6 = fit(b, 6.0, comp, true) / fit(a, 6.0, comp, true);
    EXPECT_NEAR(std::abs(g6), nbr.response(6.0), 1e-3) << comp;
    EXPECT_NEAR(std::arg(g6) * 180 / kPi, 0.0, 0.05) << comp;
    const auto slowOff = fit(a, 0.1, comp, true), slowOn = fit(b, 0.1, comp, true);
    if (std::abs(slowOff) > 0.3) {
      worstRel = std::max(worstRel, std::abs(slowOn) / std::abs(slowOff));
      EXPECT_LT(std::abs(slowOn) / std::abs(slowOff), 0.05) << comp;
    }
  }
  std::printf(
      "GSE high-pass 0.6 Hz: worst remaining fraction of the 0.1 Hz field %.4f (|H(0.1)| = %.5f)\n",
      worstRel, nbr.response(0.1));
  EXPECT_GT(compared, 1000u);
}

}  // namespace
}  // namespace staff::pipeline
