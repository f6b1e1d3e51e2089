// The kernels (issue 15): the least-squares design's frequency response computed directly from its
// taps, per rate, for the staff preset on the model tables and on a second, different table set
// (written as tables from the analytic model with other corners and low-pass order); the Toeplitz
// solver against a dense one; the design cache; the fit weight; invalid design parameters.
#include "calibration/KernelDesign.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/KernelResponse.hpp"
#include "calibration/LeastSquaresKernel.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "core/Error.hpp"

namespace staff::calibration {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// The second table set: the analytic model with a 3 Hz coil corner, a 0.45 Hz high-pass, a
// 5th-order low-pass at 9 Hz (NBR) / 160 Hz (HBR) and 0.08 V/nT (the shipped set: 4 Hz, 0.3 Hz,
// 7th order at 10 / 180 Hz, 0.05 V/nT), each axis 1% apart in corner, written to CSV tables and
// read back as the daemon would.
std::array<TransferFunction, 3> otherTables(core::BitRate rate) {
  const auto dir = std::filesystem::temp_directory_path() / "staff_kernel_design_tables";
  std::filesystem::create_directories(dir);
  std::array<TransferFunction, 3> out;
  for (int a = 0; a < 3; ++a) {
    InstrumentModelParams m;
    m.gainVPerNt = 0.08;
    m.coilCornerHz = 3.0 * (1.0 + 0.01 * a);
    m.preampHighPassHz = 0.45;
    m.lowPassOrder = 5;
    m.lowPassHz = rate == core::BitRate::kNbr ? 9.0 : 160.0;
    const auto path =
        (dir / ("other_" + std::string(core::bitRateName(rate)) + "_" + std::to_string(a) + ".csv"))
            .string();
    modelTable(m, modelFrequencies(m, 0.01, 300.0), path)
        .save(path, {"second table set of KernelDesign_test"});
    out[a] = TransferFunction::load(path);
  }
  return out;
}

struct Band {
  double lo, hi;  // the 0.1 % / 0.1 deg band
  double edge;    // the 0.5 % / 0.5 deg frequency
};

Band bandOf(core::BitRate rate) {
  return rate == core::BitRate::kHbr ? Band{1.0, 0.9 * 225.0, 0.5} : Band{0.3, 10.0, 0.2};
}

struct Figures {
  double bandGain = 0, bandPhaseDeg = 0, edgeGain = 0, edgePhaseDeg = 0, leakage = 0,
         transition = 0, noise = 0;
};

// Worst over the three components and the Nshift kept positions, on 400 points per decade.
Figures measure(const Calibration& cal, core::BitRate rate) {
  const Band b = bandOf(rate);
  Figures out;
  for (int c = 0; c < 3; ++c) {
    for (double f = b.lo; f <= b.hi; f *= std::pow(10.0, 1.0 / 400)) {
      const ResponseError e = responseError(cal, c, f);
      out.bandGain = std::max(out.bandGain, std::abs(e.gain));
      out.bandPhaseDeg = std::max(out.bandPhaseDeg, std::abs(e.phaseRad) * kDeg);
    }
    const ResponseError e = responseError(cal, c, b.edge);
    out.edgeGain = std::max(out.edgeGain, std::abs(e.gain));
    out.edgePhaseDeg = std::max(out.edgePhaseDeg, std::abs(e.phaseRad) * kDeg);
    const KernelFigures k =
        kernelFigures(cal, c, CalibrationParams::staff(rate).leastSquares.passBandStartHz);
    out.leakage = std::max(out.leakage, k.leakage);
    out.transition = std::max(out.transition, k.transitionGain);
    out.noise = std::max(out.noise, k.noiseGain);
  }
  return out;
}

void print(const char* what, core::BitRate rate, const Figures& f) {
  std::printf(
      "%s %s: band %.4f%% / %.4f deg, edge %.3f%% / %.3f deg, leakage %.3f%%, transition max |G "
      "alpha| %.4f, "
      "noise gain %.4g\n",
      what, std::string(core::bitRateName(rate)).c_str(), 100 * f.bandGain, f.bandPhaseDeg,
      100 * f.edgeGain, f.edgePhaseDeg, 100 * f.leakage, f.transition, f.noise);
}

std::string tablesCaseName(const ::testing::TestParamInfo<std::tuple<core::BitRate, bool>>& p) {
  return std::string(core::bitRateName(std::get<0>(p.param))) +
         (std::get<1>(p.param) ? "_second_tables" : "_model_tables");
}

class StaffKernels : public ::testing::TestWithParam<std::tuple<core::BitRate, bool>> {};

// issue 15 acceptance: amplitude <= 0.1 % and phase <= 0.1 deg from 1 Hz to 0.9 fs/2 (HBR), 0.3 to
// 10 Hz (NBR); <= 0.5 % / 0.5 deg at 0.5 Hz (HBR), 0.2 Hz (NBR); |G| below f_cut <= 1 % of
// |G(f_pass)|; |G| <= |1/alpha| across the transition band; white-noise gain <= the caa kernel's.
TEST_P(StaffKernels, MeetTheResponseBounds) {
  const auto [rate, other] = GetParam();
  const double fs = static_cast<double>(core::sampleRateHz(rate));
  const auto tables = other ? otherTables(rate) : testing::modelTables(testing::modelFor(rate));
  const Calibration staff(CalibrationParams::staff(rate), fs, tables);
  const Calibration caa(CalibrationParams::caa(rate), fs, tables);
  const Figures s = measure(staff, rate), c = measure(caa, rate);
  print(other ? "staff, second tables" : "staff, model tables", rate, s);
  print(other ? "caa, second tables" : "caa, model tables", rate, c);
  EXPECT_LE(s.bandGain, 1e-3);
  EXPECT_LE(s.bandPhaseDeg, 0.1);
  EXPECT_LE(s.edgeGain, 5e-3);
  EXPECT_LE(s.edgePhaseDeg, 0.5);
  EXPECT_LE(s.leakage, 0.01);
  EXPECT_LE(s.transition, 1.0);
  EXPECT_LE(s.noise, c.noise);
  // The paper's kernel of the same length does not meet them (what the design is for).
  EXPECT_GT(c.bandGain, 1e-2);
  EXPECT_GT(c.leakage, 0.5);
}

INSTANTIATE_TEST_SUITE_P(RatesAndTables, StaffKernels,
                         ::testing::Combine(::testing::Values(core::BitRate::kNbr,
                                                              core::BitRate::kHbr),
                                            ::testing::Bool()),
                         tablesCaseName);

// The response computed by KernelResponse equals the kernel applied to a sampled sinusoid.
TEST(KernelResponse, IsTheKernelAppliedToASinusoid) {
  const auto rate = core::BitRate::kNbr;
  const auto cal =
      testing::makeCalibration(CalibrationParams::staff(rate), rate, testing::modelFor(rate));
  const auto& k = cal->kernels();
  const int n = cal->params().nkern;
  for (double f : {0.05, 0.7, 3.1, 11.9}) {
    for (int q = 0; q < cal->params().nshift; ++q) {
      const int c = cal->params().firstKept() + q;
      // Output at position c of the window of x_j = cos(2 pi f (j - c) / fs + 0.3): Re(G e^{0.3
      // i}).
      double y = 0.0;
      for (int j = 0; j < n; ++j)
        y += k.components[1].kernels[q][j] *
             std::cos(2 * std::numbers::pi * f * (j - c) / 25.0 + 0.3);
      const auto g = kernelResponse(k, 1, q, f);
      EXPECT_NEAR(y, (g * std::polar(1.0, 0.3)).real(), 1e-9 * std::abs(g) + 1e-12) << f;
    }
  }
}

// Levinson's recursion against Eigen's dense LDLT on a random positive definite Toeplitz matrix
// (the autocorrelation of a positive spectrum, condition number <= 4): relative error ~ n eps.
TEST(LeastSquaresKernel, ToeplitzSolverEqualsADenseSolve) {
  const int n = 300;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  const int m = 4 * n;
  std::vector<double> w(static_cast<std::size_t>(m / 2 + 1));
  for (double& v : w) v = u(rng);
  std::vector<double> column(static_cast<std::size_t>(n));
  for (int t = 0; t < n; ++t) {
    double s = w[0] + w[m / 2] * std::cos(std::numbers::pi * t);
    for (int k = 1; k < m / 2; ++k) s += 2.0 * w[k] * std::cos(2 * std::numbers::pi * k * t / m);
    column[t] = s;
  }
  Eigen::MatrixXd t(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) t(i, j) = column[static_cast<std::size_t>(std::abs(i - j))];
  std::vector<std::vector<double>> rhs(2, std::vector<double>(n));
  for (auto& b : rhs)
    for (double& v : b) v = u(rng) - 1.25;
  const auto original = rhs;
  ASSERT_TRUE(solveSymmetricToeplitz(column, rhs));
  const auto ldlt = t.ldlt();
  for (int s = 0; s < 2; ++s) {
    const Eigen::VectorXd x = ldlt.solve(Eigen::Map<const Eigen::VectorXd>(original[s].data(), n));
    const Eigen::VectorXd got = Eigen::Map<const Eigen::VectorXd>(rhs[s].data(), n);
    EXPECT_LE((got - x).norm(), 100 * n * std::numeric_limits<double>::epsilon() * x.norm());
  }
  // Not positive definite: refused.
  std::vector<std::vector<double>> one{{1.0, 1.0}};
  EXPECT_FALSE(solveSymmetricToeplitz({1.0, 2.0}, one));
}

// Calibrations of the same parameters and table values share one design, whatever the tables' file
// names (four spacecraft with one table set design once); other values design again.
TEST(KernelDesign, OneDesignPerParametersAndTableValues) {
  const auto rate = core::BitRate::kNbr;
  const auto model = testing::modelFor(rate);
  auto tables = testing::modelTables(model);
  const CalibrationParams p = CalibrationParams::staff(rate);
  const std::uint64_t before = kernelDesignsRun();
  const Calibration a(p, 25.0, tables);
  std::array<TransferFunction, 3> renamed{TransferFunction(tables[0].nodes(), "sc1"),
                                          TransferFunction(tables[1].nodes(), "sc1"),
                                          TransferFunction(tables[2].nodes(), "sc1")};
  const Calibration b(p, 25.0, renamed);
  EXPECT_EQ(&a.kernels(), &b.kernels());
  EXPECT_EQ(kernelDesignsRun(), before + 1);
  auto nodes = tables[2].nodes();
  nodes[10].gainVPerNt *= 1.0 + 1e-12;
  tables[2] = TransferFunction(nodes, "changed");
  const Calibration c(p, 25.0, tables);
  EXPECT_NE(&a.kernels(), &c.kernels());
  CalibrationParams q = p;
  q.leastSquares.stopBandWeight = 20.0;
  const Calibration d(q, 25.0, renamed);
  EXPECT_NE(&a.kernels(), &d.kernels());
  EXPECT_EQ(kernelDesignsRun(), before + 3);
}

// The disk cache (issue 14: a second start designs nothing): a second process (the in-memory cache
// emptied by dropping every calibration) loads the taps bit for bit instead of designing; a file
// damaged, truncated or of another key is ignored with a warning and replaced; off by default.
TEST(KernelDesign, DiskCacheLoadsTheSameTapsAndIgnoresBadFiles) {
  const auto rate = core::BitRate::kNbr;
  const auto tables = testing::modelTables(testing::modelFor(rate));
  CalibrationParams p = CalibrationParams::staff(rate);
  p.leastSquares.stopBandWeight = 17.0;  // a design no other test holds in memory
  const auto dir =
      std::filesystem::temp_directory_path() / ("staff_kernel_cache_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::vector<std::string> warnings;
  setKernelCache({dir.string(), [&](const std::string& m) { warnings.push_back(m); }});
  std::vector<std::vector<double>> reference;
  auto design = [&] {  // one "process": a calibration built and dropped
    const Calibration c(p, 25.0, tables);
    return c.kernels().components[1].kernels;
  };
  const std::uint64_t designed = kernelDesignsRun();
  const KernelCacheCounts c0 = kernelCacheCounts();
  reference = design();
  ASSERT_EQ(kernelCacheCounts().written, c0.written + 1);
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(design(), reference);  // loaded: bit for bit
  EXPECT_EQ(kernelCacheCounts().loaded, c0.loaded + 1);
  EXPECT_TRUE(warnings.empty());
  // Damaged: one tap byte flipped; truncated; another key (a renamed file of another design).
  auto damage = [&](auto&& how) {
    std::string bytes;
    {
      std::ifstream in(files[0], std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    how(bytes);
    std::ofstream(files[0], std::ios::binary | std::ios::trunc) << bytes;
    const std::size_t w = warnings.size();
    EXPECT_EQ(design(), reference);  // designed again
    EXPECT_EQ(warnings.size(), w + 1);
    EXPECT_EQ(design(), reference);  // and the replaced file loads
    EXPECT_EQ(warnings.size(), w + 1);
  };
  damage([](std::string& b) { b[b.size() / 2] ^= 0x10; });
  damage([](std::string& b) { b.resize(b.size() - 9); });
  damage([](std::string& b) {  // another key with a valid checksum
    b[20] ^= 0x01;
    b.resize(b.size() - 8);
    const std::uint64_t sum = fnv1a(b.data(), b.size());
    b.append(reinterpret_cast<const char*>(&sum), 8);
  });
  for (const auto& w : warnings) EXPECT_NE(w.find("ignored"), std::string::npos) << w;
  EXPECT_EQ(kernelDesignsRun(), designed + 8);  // every Calibration above designed or loaded
  EXPECT_EQ(kernelCacheCounts().ignored, c0.ignored + 3);
  setKernelCache({});
  std::filesystem::remove_all(dir);
  EXPECT_EQ(design(), reference);  // off: designed, no file written
  EXPECT_FALSE(std::filesystem::exists(dir));
}

// The fit weight: the kernel's window (caa), the staff preset's Blackman (NBR) or pedestal-free
// Kaiser (HBR) of the whole window, a Hann, or a gaussian of its own sigma, centred on the window.
TEST(KernelDesign, FitWeightIsTheWindowOrItsOwnShape) {
  for (auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const double fs = static_cast<double>(core::sampleRateHz(rate));
    const auto model = testing::modelFor(rate);
    const auto caa = testing::makeCalibration(CalibrationParams::caa(rate), rate, model);
    EXPECT_EQ(caa->kernels().fitWeight, caa->kernels().window);
    const auto staff = testing::makeCalibration(CalibrationParams::staff(rate), rate, model);
    const int n = staff->params().nkern;
    const auto& u = staff->kernels().fitWeight;
    ASSERT_EQ(u.size(), static_cast<std::size_t>(n));
    for (int j : {0, n / 4, n / 2 - 1, n / 2, n - 1}) {
      const double x = (j - (n - 1) / 2.0) / n, a = 2 * std::numbers::pi * x;
      const double beta = 6.75;
      const double expected =
          rate == core::BitRate::kNbr
              ? 0.42 + 0.5 * std::cos(a) + 0.08 * std::cos(2 * a)  // Blackman
              : (std::cyl_bessel_i(0.0, beta * std::sqrt(1.0 - 4.0 * x * x)) - 1.0) /
                    (std::cyl_bessel_i(0.0, beta) - 1.0);
      EXPECT_NEAR(u[j], expected, 1e-14) << j;
    }
    // Zero at the ends (the Kaiser without its pedestal too): half a sample from 0.
    EXPECT_LT(u[0], 1e-4);
    CalibrationParams h = CalibrationParams::staff(rate);
    h.fitWindow.kind = FitWindowKind::kHann;
    const auto hann = testing::makeCalibration(h, rate, model);
    for (int j : {0, n / 4, n / 2, n - 1})
      EXPECT_NEAR(hann->kernels().fitWeight[j],
                  0.5 + 0.5 * std::cos(2 * std::numbers::pi * (j - (n - 1) / 2.0) / n), 1e-15);
    CalibrationParams g = CalibrationParams::staff(rate);
    g.fitWindow.kind = FitWindowKind::kGaussian;
    g.fitWindow.widthS = 2.5;
    const auto gauss = testing::makeCalibration(g, rate, model);
    for (int j : {0, n / 4, n / 2, n - 1})
      EXPECT_NEAR(gauss->kernels().fitWeight[j],
                  std::exp(-0.5 * std::pow((j - (n - 1) / 2.0) / (2.5 * fs), 2)), 1e-15);
    // A shorter Blackman is zero outside its length.
    g.fitWindow.kind = FitWindowKind::kBlackman;
    g.fitWindow.widthS = 0.5 * n / fs;
    const auto half = testing::makeCalibration(g, rate, model);
    EXPECT_EQ(half->kernels().fitWeight[n / 8], 0.0);
    EXPECT_NEAR(half->kernels().fitWeight[n / 2], 1.0, 1e-4);  // half a sample from the centre
  }
}

TEST(KernelDesign, InvalidDesignParametersAreRejected) {
  auto expectField = [](CalibrationParams p, const std::string& field) {
    try {
      p.validate(450.0, "calibration.hbr");
      ADD_FAILURE() << "no error for " << field;
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.field(), field);
      EXPECT_FALSE(e.fix().empty());
    }
  };
  const CalibrationParams base = CalibrationParams::staff(core::BitRate::kHbr);
  CalibrationParams p = base;
  p.leastSquares.passBandStartHz = 0.05;  // below f_cut
  expectField(p, "calibration.hbr.least_squares.pass_band_start_hz");
  p = base;
  p.leastSquares.passBandEndHz = 0.4;
  expectField(p, "calibration.hbr.least_squares.pass_band_end_hz");
  p = base;
  p.leastSquares.stopBandWeight = 0.0;
  expectField(p, "calibration.hbr.least_squares.stop_band_weight");
  p = base;
  p.leastSquares.transitionWeight = -1.0;
  expectField(p, "calibration.hbr.least_squares.transition_weight");
  for (const int stride : {0, -3, 4097}) {
    p = base;
    p.toneTrackingStride = stride;
    expectField(p, "calibration.hbr.tone_tracking_stride");
  }
  p = base;
  p.leastSquares.gridDensity = 1;
  expectField(p, "calibration.hbr.least_squares.grid_density");
  p = base;
  p.fitWindow.widthS = 10.0;  // a Blackman longer than the 9.1 s window
  expectField(p, "calibration.hbr.fit_window.width_s");
  p = base;
  p.fitWindow.kind = FitWindowKind::kGaussian;
  p.fitWindow.widthS = 0.001;  // a sigma under 2 samples
  expectField(p, "calibration.hbr.fit_window.width_s");
  p.fitWindow.widthS = 2.5;
  p.fitWindow.widthSpinPeriods = 0.5;  // and in spin periods too
  expectField(p, "calibration.hbr.fit_window.width_spin_periods");
  p = base;
  p.fitWeights = FitWeights::kUniform;
  expectField(p, "calibration.hbr.fit_weights");
  p = base;
  p.fitWindow.kind = FitWindowKind::kGaussian;
  p.fitWindow.widthSpinPeriods = 0.625;
  p.fitWindow.nominalSpinPeriodS = 0.1;
  expectField(p, "calibration.hbr.fit_window.nominal_spin_period_s");
  p.fitWindow.nominalSpinPeriodS = 4.0;
  EXPECT_NO_THROW(p.validate(450.0));
  CalibrationParams k = base;
  k.fitWindow.kaiserBeta = 0.1;
  expectField(k, "calibration.hbr.fit_window.kaiser_beta");
  EXPECT_DOUBLE_EQ(p.fitWindow.widthSeconds(), 2.5);
  // The fit span (issue 15, cal3): its fields, and that it needs a window-weighted spin fit.
  CalibrationParams q = base;
  q.fitSpan.spanS = -1.0;
  expectField(q, "calibration.hbr.fit_span.span_s");
  q.fitSpan.spanS = 20.0;
  q.fitSpan.stepS = 1.2;  // above Nkern / (8 fs) = 1.14 s at HBR
  expectField(q, "calibration.hbr.fit_span.step_s");
  q.fitSpan.stepS = 0.5;
  EXPECT_NO_THROW(q.validate(450.0));
  q.fitSpan.kaiserBeta = 60.0;
  expectField(q, "calibration.hbr.fit_span.kaiser_beta");
  q.fitSpan.kaiserBeta = 7.0;
  q.fitSpan.changeNt = -2.0;
  expectField(q, "calibration.hbr.fit_span.change_nt");
  q.fitSpan.changeNt = 2.0;
  q.fitWeights = FitWeights::kUniform;
  q.fitWindow = FitWindow{};
  expectField(q, "calibration.hbr.fit_span.span_s");
}

// The paper's presets keep their calibration id text (the kernel design and fit window are only
// described when they differ from the paper's).
TEST(KernelDesign, PaperPresetsDescribeAsBefore) {
  EXPECT_EQ(CalibrationParams::caa(core::BitRate::kHbr).describe().find("design"),
            std::string::npos);
  EXPECT_EQ(CalibrationParams::themis(core::BitRate::kNbr).describe().find("fit_window"),
            std::string::npos);
  const std::string s = CalibrationParams::staff(core::BitRate::kHbr).describe();
  EXPECT_NE(s.find("design=least_squares"), std::string::npos) << s;
  EXPECT_NE(s.find("fit_window=kaiser"), std::string::npos) << s;
  EXPECT_NE(s.find("fit_beta=6.75"), std::string::npos) << s;
  EXPECT_NE(s.find("tracking=slope"), std::string::npos) << s;
}

}  // namespace
}  // namespace staff::calibration
