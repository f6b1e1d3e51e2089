// Tests of calibration/TransferFunction and InstrumentModel: interpolation, corrections
// (paper 3.2), tables, coverage errors.
#include "calibration/TransferFunction.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <numbers>

#include "calibration/InstrumentModel.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "core/Error.hpp"

namespace staff::calibration {
namespace {

using cd = std::complex<double>;

TEST(TransferFunction, ExactAtNodes) {
  const auto p = InstrumentModelParams::nominal(core::BitRate::kHbr);
  const auto tf = modelTable(p, modelFrequencies(p, 0.01, 300.0), "model");
  for (const auto& n : tf.nodes()) {
    const cd a = tf.evaluate(n.frequencyHz);
    const cd m = instrumentResponse(p, n.frequencyHz);
    // Exact up to rounding in polar(): a few ulps times the (unwrapped) phase in radians.
    const double phaseRad = std::abs(n.phaseDeg) * std::numbers::pi / 180.0;
    EXPECT_LE(std::abs(a - m) / std::abs(m),
              4 * std::numeric_limits<double>::epsilon() * (1.0 + phaseRad));
  }
}

TEST(TransferFunction, WithinOnePermilleOfTheModelBetweenNodes) {
  // The shipped tables (config/transfer-functions) use modelFrequencies(); between nodes the
  // log-gain/phase interpolation stays within 1e-3 of the model (issue 3 acceptance), checked on a
  // fine grid, not only at the midpoints the node generator looked at.
  for (auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const auto p = InstrumentModelParams::nominal(rate);
    const auto tf = modelTable(p, modelFrequencies(p, 0.01, 300.0), "model");
    double worst = 0.0;
    for (double f : logFrequencies(0.01, 300.0, 2000)) {
      const cd m = instrumentResponse(p, f);
      worst = std::max(worst, std::abs(tf.evaluate(f) - m) / std::abs(m));
    }
    EXPECT_LT(worst, 1e-3) << core::bitRateName(rate);
    EXPECT_LT(tf.nodes().size(), 400u);  // a table a person can still read
  }
}

TEST(TransferFunction, NegativeFrequencyIsConjugate) {
  const auto tf = modelTable(InstrumentModelParams::nominal(core::BitRate::kNbr),
                             logFrequencies(0.1, 20, 10), "m");
  EXPECT_EQ(tf.evaluate(-3.3), std::conj(tf.evaluate(3.3)));
}

TEST(TransferFunction, LinearComplexModeIsLinearInFAndClamped) {
  const TransferFunction tf({{1.0, 1.0, 0.0}, {3.0, 2.0, 90.0}}, "two nodes");
  // Half way in f: (1 + 2i) / 2.
  const cd mid = tf.evaluate(2.0, Interpolation::kLinearComplex);
  EXPECT_NEAR(mid.real(), 0.5, 1e-15);
  EXPECT_NEAR(mid.imag(), 1.0, 1e-15);
  EXPECT_NEAR(std::abs(tf.evaluate(10.0, Interpolation::kLinearComplex) - cd(0, 2)), 0.0, 1e-15);
  EXPECT_NEAR(std::abs(tf.evaluate(0.1, Interpolation::kLinearComplex) - cd(1, 0)), 0.0, 1e-15);
  // Log mode at the geometric mean: gain sqrt(2), phase 45 deg.
  const cd lg = tf.evaluate(std::sqrt(3.0), Interpolation::kLogGainPhase);
  EXPECT_NEAR(std::abs(lg), std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(std::arg(lg) * 180 / std::numbers::pi, 45.0, 1e-12);
}

TEST(TransferFunction, PhaseIsUnwrapped) {
  const TransferFunction tf({{1.0, 1.0, 170.0}, {2.0, 1.0, -170.0}}, "wrap");
  EXPECT_NEAR(tf.nodes()[1].phaseDeg, 190.0, 1e-12);
  // Interpolating across the wrap goes through 180, not through 0.
  const cd mid = tf.evaluate(std::sqrt(2.0));
  EXPECT_NEAR(std::abs(std::arg(mid)) * 180 / std::numbers::pi, 180.0, 1e-9);
}

TEST(TransferFunction, FtCorrByHand) {
  // f = 0: 1.1. f = 85 Hz: 1.1 (1 + j) / (1 + j 85/102).
  EXPECT_NEAR(std::abs(ftCorr(0.0) - cd(1.1, 0)), 0.0, 1e-15);
  const cd den(1.0, 85.0 / 102.0);
  const cd expected = 1.1 * cd(1.0, 1.0) / den;
  // (1 + j)(1 - j 0.8333) / (1 + 0.6944) = (1.8333 + 0.1667 j) / 1.6944
  EXPECT_NEAR(expected.real(), 1.1 * (1.0 + 85.0 / 102.0) / (1.0 + std::pow(85.0 / 102.0, 2)),
              1e-14);
  EXPECT_NEAR(expected.imag(), 1.1 * (1.0 - 85.0 / 102.0) / (1.0 + std::pow(85.0 / 102.0, 2)),
              1e-14);
  EXPECT_NEAR(std::abs(ftCorr(85.0) - expected), 0.0, 1e-15);
  const TransferFunction tf({{1.0, 0.5, 10.0}, {85.0, 0.2, -30.0}}, "t");
  const auto corrected = applyFtCorr(tf, FtCorrMode::kMultiply);
  const cd v85 = std::polar(0.2, -30.0 * std::numbers::pi / 180) * expected;
  EXPECT_NEAR(std::abs(corrected.evaluate(85.0) - v85), 0.0, 1e-15);
  const auto divided = applyFtCorr(tf, FtCorrMode::kDivide);
  EXPECT_NEAR(
      std::abs(divided.evaluate(85.0) * expected - std::polar(0.2, -30.0 * std::numbers::pi / 180)),
      0.0, 1e-15);
}

TEST(TransferFunction, Sc1IsTheComplexMeanByHand) {
  // Three tables with the same nodes: at f = 1 Hz alphas 1, i, -1 -> mean i/3; at 2 Hz 2, 2, 2
  // -> 2.
  const TransferFunction a({{1.0, 1.0, 0.0}, {2.0, 2.0, 0.0}}, "a");
  const TransferFunction b({{1.0, 1.0, 90.0}, {2.0, 2.0, 0.0}}, "b");
  const TransferFunction c({{1.0, 1.0, 180.0}, {2.0, 2.0, 0.0}}, "c");
  const auto mean = complexMean({a, b, c}, "sc1");
  EXPECT_NEAR(std::abs(mean.evaluate(1.0) - cd(0, 1.0 / 3.0)), 0.0, 1e-15);
  EXPECT_NEAR(std::abs(mean.evaluate(2.0) - cd(2, 0)), 0.0, 1e-15);
}

TEST(TransferFunction, SmoothingBridgesPowerLineBumps) {
  std::vector<TransferFunctionNode> nodes;
  for (double f = 40; f <= 60; f += 1.0) nodes.push_back({f, f == 50.0 ? 2.0 : 1.0, 0.0});
  const auto smooth = smoothAround(TransferFunction(nodes, "bumpy"), {50.0}, 1.5);
  EXPECT_NEAR(std::abs(smooth.evaluate(50.0)), 1.0, 1e-14);
  EXPECT_NEAR(std::abs(smooth.evaluate(45.0)), 1.0, 1e-14);
}

TEST(TransferFunction, CoverageErrorNamesFileAndRange) {
  const TransferFunction tf({{0.5, 1.0, 0.0}, {10.0, 1.0, 0.0}}, "sc2_nbr_x.csv");
  try {
    tf.requireCoverage(0.1, 12.5);
    FAIL() << "expected a ConfigError";
  } catch (const core::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sc2_nbr_x.csv"), std::string::npos) << what;
    EXPECT_NE(what.find("0.1 to 12.5"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(tf.requireCoverage(0.5, 10.0));
}

TEST(TransferFunction, CsvRoundTripAndErrors) {
  const std::string dir = ::testing::TempDir();
  const auto tf = modelTable(InstrumentModelParams::nominal(core::BitRate::kNbr),
                             logFrequencies(0.05, 20, 5), "m");
  tf.save(dir + "/tf.csv", {"MODEL TABLE"});
  const auto back = TransferFunction::load(dir + "/tf.csv");
  ASSERT_EQ(back.nodes().size(), tf.nodes().size());
  for (std::size_t i = 0; i < tf.nodes().size(); ++i) {
    EXPECT_EQ(back.nodes()[i].frequencyHz, tf.nodes()[i].frequencyHz);
    EXPECT_EQ(back.nodes()[i].gainVPerNt, tf.nodes()[i].gainVPerNt);
  }
  auto write = [&](const std::string& text) {
    std::ofstream(dir + "/bad.csv") << text;
    return dir + "/bad.csv";
  };
  EXPECT_THROW(TransferFunction::load(write("f,g,p\n1,1,0\n2,1,0\n")), core::ConfigError);
  EXPECT_THROW(
      TransferFunction::load(write("frequency_hz,gain_v_per_nt,phase_deg\n1,1,0\n1,1,0\n")),
      core::ConfigError);
  EXPECT_THROW(
      TransferFunction::load(write("frequency_hz,gain_v_per_nt,phase_deg\n1,-1,0\n2,1,0\n")),
      core::ConfigError);
  EXPECT_THROW(TransferFunction::load(write("frequency_hz,gain_v_per_nt,phase_deg\n1,1\n2,1,0\n")),
               core::ConfigError);
  EXPECT_THROW(TransferFunction::load(dir + "/does-not-exist.csv"), core::ConfigError);
  try {
    TransferFunction::load(write("frequency_hz,gain_v_per_nt,phase_deg\n1,1,0\n2,x,0\n"));
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3"), std::string::npos) << e.what();
  }
}

TEST(InstrumentModel, ShapeOfThePaper) {
  const auto nbr = InstrumentModelParams::nominal(core::BitRate::kNbr);
  const auto hbr = InstrumentModelParams::nominal(core::BitRate::kHbr);
  // 7th-order low-pass: -42 dB per octave well above the corner.
  const double drop = 20 * std::log10(std::abs(instrumentResponse(nbr, 80.0)) /
                                      std::abs(instrumentResponse(nbr, 40.0)));
  EXPECT_NEAR(drop, -42.1, 0.3);
  EXPECT_NEAR(std::abs(instrumentResponse(hbr, 180.0)) / std::abs(instrumentResponse(hbr, 60.0)),
              1 / std::sqrt(2.0), 0.01);
  // First-order high-passes: +40 dB/decade (coil and preamplifier) well below 0.3 Hz.
  const double rise = 20 * std::log10(std::abs(instrumentResponse(nbr, 0.01)) /
                                      std::abs(instrumentResponse(nbr, 0.001)));
  EXPECT_NEAR(rise, 40.0, 0.1);
  // Per-unit spread below 2% (paper 3.3) between any two units over 0.1-180 Hz.
  for (double f : {0.1, 1.0, 10.0, 100.0, 180.0}) {
    double lo = 1e9, hi = 0;
    for (int sc = 1; sc <= 4; ++sc) {
      for (int ax = 0; ax < 3; ++ax) {
        const double g = std::abs(
            instrumentResponse(InstrumentModelParams::unit(core::BitRate::kHbr, sc, ax), f));
        lo = std::min(lo, g);
        hi = std::max(hi, g);
      }
    }
    EXPECT_LT((hi - lo) / lo, 0.02) << f;
  }
}

}  // namespace
}  // namespace staff::calibration

namespace staff::calibration {
namespace {

TEST(TransferFunctionSet, LoadsTheShippedModelTablesWithCorrections) {
  TransferFunctionConfig cfg;
  cfg.directory = std::string(STAFF_SOURCE_DIR) + "/config/transfer-functions";
  const auto plain = TransferFunctionSet::load(cfg, {1, 2, 3, 4});
  for (int sc = 1; sc <= 4; ++sc) {
    for (auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
      const auto& t = plain.get(sc, rate);
      for (int axis = 0; axis < 3; ++axis) {
        // The shipped tables are the model of their unit, within the table tolerance.
        const auto p = InstrumentModelParams::unit(rate, sc, axis);
        for (double f : {0.1, 1.0, 7.0, 100.0}) {
          const cd m = instrumentResponse(p, f);
          EXPECT_LT(std::abs(t[axis].evaluate(f) - m) / std::abs(m), 1e-3);
        }
        t[axis].requireCoverage(0.1, static_cast<double>(core::sampleRateHz(rate)) / 2.0);
      }
    }
  }
  cfg.ftCorr = true;
  cfg.sc1FromMean = true;
  const auto corrected = TransferFunctionSet::load(cfg, {1, 2, 3, 4});
  // FT_CORR is applied at the nodes: at a node of the SC2 table the corrected value is the product.
  const auto& sc2 = plain.get(2, core::BitRate::kNbr)[0];
  for (std::size_t i = 0; i < sc2.nodes().size(); i += 37) {
    const double f = sc2.nodes()[i].frequencyHz;
    const cd c2 = corrected.get(2, core::BitRate::kNbr)[0].evaluate(f);
    EXPECT_NEAR(std::abs(c2 - sc2.evaluate(f) * ftCorr(f)), 0.0, 1e-13 * std::abs(c2)) << f;
  }
  // SC1 is the complex mean of the corrected SC2-4 tables at its (union) nodes.
  const auto& sc1 = corrected.get(1, core::BitRate::kNbr)[0];
  for (std::size_t i = 0; i < sc1.nodes().size(); i += 41) {
    const double f = sc1.nodes()[i].frequencyHz;
    cd mean = 0;
    for (int sc = 2; sc <= 4; ++sc) mean += corrected.get(sc, core::BitRate::kNbr)[0].evaluate(f);
    mean /= 3.0;
    EXPECT_NEAR(std::abs(sc1.evaluate(f) - mean), 0.0, 1e-13 * std::abs(mean)) << f;
  }
  EXPECT_NE(plain.fingerprint(), corrected.fingerprint());
  EXPECT_FALSE(TransferFunctionSet::load(cfg, {2}).has(3, core::BitRate::kNbr));
  cfg.directory = "/nonexistent";
  try {
    TransferFunctionSet::load(cfg, {3});
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sc3_nbr_x.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace staff::calibration
