// Tests of monitors/SensitivityCurve: the shipped table is exactly the derivation, the derivation's
// anchors and ADC term, interpolation between rows against the derivation, and load errors.
#include "monitors/SensitivityCurve.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "calibration/InstrumentModel.hpp"
#include "core/Error.hpp"

namespace staff::monitors {
namespace {

const std::string kShipped =
    std::string(STAFF_SOURCE_DIR) + "/config/sensitivity/staff-sc-sensitivity.csv";

// config/sensitivity/staff-sc-sensitivity.csv is what staff_make_sensitivity_table writes, to the
// last bit (17 significant digits): regenerate it when the derivation changes.
TEST(SensitivityCurve, ShippedTableIsTheDerivation) {
  const SensitivityCurve shipped = SensitivityCurve::load(kShipped);
  const auto derived = deriveSensitivityTable();
  ASSERT_EQ(shipped.rows().size(), derived.size());
  for (std::size_t i = 0; i < derived.size(); ++i) {
    EXPECT_EQ(shipped.rows()[i].frequencyHz, derived[i].frequencyHz) << i;
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(shipped.rows()[i].psdNt2PerHz[c], derived[i].psdNt2PerHz[c]) << i;
  }
  EXPECT_EQ(derived.front().frequencyHz, 0.01);
  EXPECT_EQ(derived.back().frequencyHz, 4000.0);
}

TEST(SensitivityCurve, AnchorsSlopesAndTheAdcTerm) {
  for (const auto& [f, pt] : kSensorAnchorsHzPt)
    EXPECT_NEAR(sensorSensitivityNt2PerHz(f), pt * pt * 1e-6, 1e-12 * pt * pt * 1e-6);
  EXPECT_NEAR(sensorSensitivityNt2PerHz(1.0), 2.5e-5, 1e-18);  // f^-1 in amplitude below 10 Hz
  EXPECT_NEAR(sensorSensitivityNt2PerHz(0.1), 2.5e-3, 1e-16);
  // ADC: (10/65535)^2 / (6 fs) V^2/Hz over |alpha|^2.
  const double q = 10.0 / 65535.0;
  const double g = std::abs(calibration::instrumentResponse(
      calibration::InstrumentModelParams::nominal(core::BitRate::kNbr), 5.0));
  EXPECT_NEAR(adcNoiseNt2PerHz(core::BitRate::kNbr, 5.0), q * q / (6.0 * 25.0) / (g * g), 1e-20);
  // What it does to the NBR column (paper Sect. 4: the floor rises at and above the 10 Hz cut-off):
  // 1.6x the sensor alone at 10 Hz, more than 5x at 12 Hz; HBR within 2 % of it at 10 Hz.
  const auto rows = deriveSensitivityTable();
  const SensitivityCurve c(rows, "derived");
  EXPECT_NEAR(c.psdNt2PerHz(10.0, SensitivityColumn::kNbr) /
                  c.psdNt2PerHz(10.0, SensitivityColumn::kSensor),
              1.58, 0.01);
  EXPECT_GT(c.psdNt2PerHz(12.0, SensitivityColumn::kNbr) /
                c.psdNt2PerHz(12.0, SensitivityColumn::kSensor),
            5.0);
  EXPECT_LT(c.psdNt2PerHz(10.0, SensitivityColumn::kHbr) /
                c.psdNt2PerHz(10.0, SensitivityColumn::kSensor),
            1.02);
  EXPECT_EQ(sensitivityColumnFor(core::BitRate::kHbr), SensitivityColumn::kHbr);
}

// Between rows (100 per decade) the log-log reading is within 0.5 % of the derivation (the worst
// at the 7th-order low-pass corners, where the ADC term bends fastest); beyond the ends the end
// slopes continue.
TEST(SensitivityCurve, ReadingBetweenRowsFollowsTheDerivation) {
  const SensitivityCurve c = SensitivityCurve::load(kShipped);
  double worst = 0.0;
  for (double x = -1.9; x < 3.6; x += 0.00137) {
    const double f = std::pow(10.0, x);
    for (core::BitRate r : {core::BitRate::kNbr, core::BitRate::kHbr}) {
      if (f > 0.5 * static_cast<double>(core::sampleRateHz(r))) continue;
      const double exact = sensorSensitivityNt2PerHz(f) + adcNoiseNt2PerHz(r, f);
      worst = std::max(worst, std::abs(c.psdNt2PerHz(f, sensitivityColumnFor(r)) / exact - 1.0));
    }
    EXPECT_NEAR(c.psdNt2PerHz(f, SensitivityColumn::kSensor) / sensorSensitivityNt2PerHz(f), 1.0,
                1e-12);
  }
  std::printf("worst reading error between rows below Nyquist: %.2e\n", worst);
  EXPECT_LT(worst, 5e-3);
  EXPECT_NEAR(c.psdNt2PerHz(0.001, SensitivityColumn::kSensor), 0.25 * 100.0, 1e-6);
}

TEST(SensitivityCurve, LoadErrorsNameTheFile) {
  const std::string dir = std::string(STAFF_BINARY_DIR) + "/tests/monitors/";
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + name) << text;
    return dir + name;
  };
  auto problem = [](const std::string& path) {
    try {
      SensitivityCurve::load(path);
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.field(), path);
      return e.problem();
    }
    return std::string("accepted");
  };
  const std::string header = "frequency_hz,sensor_nt2_per_hz,nbr_nt2_per_hz,hbr_nt2_per_hz\n";
  EXPECT_EQ(problem(dir + "missing.csv"), "cannot be read");
  EXPECT_NE(problem(write("badheader.csv", "f,a,b,c\n1,1,1,1\n")).find("header"),
            std::string::npos);
  EXPECT_NE(problem(write("order.csv", header + "2,1,1,1\n1,1,1,1\n")).find("ascending"),
            std::string::npos);
  EXPECT_NE(problem(write("negative.csv", header + "1,1,1,1\n2,-1,1,1\n")).find("positive"),
            std::string::npos);
  EXPECT_NE(problem(write("short.csv", header + "1,1,1\n")).find("four numbers"),
            std::string::npos);
  EXPECT_EQ(problem(write("ok.csv", "# c\n" + header + "1,1,1,1\n2,0.5,0.5,0.5\n")), "accepted");
}

}  // namespace
}  // namespace staff::monitors
