// issue 15: the calibration's configuration (the staff preset, kernel_design, least_squares,
// fit_window, tone_tracking and their errors) and the commands `staff tf-response` and
// `staff calibrate --frame scs`, run as processes.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "calibration/InstrumentModel.hpp"
#include "config/DaemonConfig.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;
using test::ChildProcess;
using test::TempDir;

const std::string kStaff = STAFF_CLI;
const std::string kSource = STAFF_SOURCE_DIR;

std::string configWith(const TempDir& dir, const std::string& calibration) {
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << "transfer_functions { directory: \"" << kSource
                      << "/config/transfer-functions\" }\n"
                      << "spacecraft { id: 2 }\n"
                      << "calibration {\n"
                      << calibration << "\n}\n";
  return path;
}

TEST(CalibrationConfig, StaffPresetAndOverridesLoadAndRoundTrip) {
  TempDir dir;
  const auto cfg =
      loadDaemonConfig(configWith(dir,
                                  "preset: \"staff\"\n"
                                  "nbr { least_squares { stop_band_weight: 20 } }\n"
                                  "hbr { fit_window { shape: GAUSSIAN width_spin_periods: 0.5 } "
                                  "tone_tracking: TONE_TRACKING_OFF }"));
  EXPECT_EQ(cfg.preset, "staff");
  EXPECT_EQ(cfg.nbr.kernelDesign, calibration::KernelDesign::kLeastSquares);
  EXPECT_EQ(cfg.nbr.leastSquares.stopBandWeight, 20.0);
  EXPECT_EQ(cfg.nbr.leastSquares.passBandStartHz, 0.2);
  EXPECT_EQ(cfg.nbr.fitWindow.kind, calibration::FitWindowKind::kBlackman);
  EXPECT_EQ(cfg.nbr.toneTracking, calibration::ToneTracking::kSlope);
  EXPECT_EQ(cfg.hbr.fitWindow.kind, calibration::FitWindowKind::kGaussian);
  EXPECT_DOUBLE_EQ(cfg.hbr.fitWindow.widthSeconds(), 2.0);
  EXPECT_EQ(cfg.hbr.toneTracking, calibration::ToneTracking::kOff);
  // The effective configuration loads again to the same parameters.
  const std::string again = dir.file("again.textproto");
  std::ofstream(again) << effectiveConfigText(cfg);
  const auto cfg2 = loadDaemonConfig(again);
  EXPECT_EQ(cfg2.nbr.describe(), cfg.nbr.describe());
  EXPECT_EQ(cfg2.hbr.describe(), cfg.hbr.describe());
  // The Kaiser fit window and its beta, parsed and written back.
  const auto kaiser =
      loadDaemonConfig(configWith(dir,
                                  "preset: \"staff\"\n"
                                  "nbr { fit_window { shape: KAISER kaiser_beta: 8.5 } }"));
  EXPECT_EQ(kaiser.nbr.fitWindow.kind, calibration::FitWindowKind::kKaiser);
  EXPECT_EQ(kaiser.nbr.fitWindow.kaiserBeta, 8.5);
  EXPECT_EQ(kaiser.hbr.fitWindow.kind, calibration::FitWindowKind::kKaiser);
  EXPECT_EQ(kaiser.hbr.fitWindow.kaiserBeta, 6.75);
  std::ofstream(again) << effectiveConfigText(kaiser);
  EXPECT_EQ(loadDaemonConfig(again).nbr.describe(), kaiser.nbr.describe());
  EXPECT_NE(kaiser.nbr.describe().find("fit_beta=8.5"), std::string::npos) << kaiser.nbr.describe();
  // caa keeps the paper's method: windowed inverse kernels, the window as fit weight, no tracking.
  const auto caa = loadDaemonConfig(configWith(dir, "preset: \"caa\""));
  EXPECT_EQ(caa.hbr.kernelDesign, calibration::KernelDesign::kWindowedInverse);
  EXPECT_EQ(caa.hbr.fitWindow.kind, calibration::FitWindowKind::kKernelWindow);
  EXPECT_EQ(caa.hbr.toneTracking, calibration::ToneTracking::kOff);
  EXPECT_EQ(caa.hbr.describe(),
            calibration::CalibrationParams::caa(core::BitRate::kHbr).describe());
}

TEST(CalibrationConfig, BadDesignAndFitWindowValuesNameTheirLine) {
  TempDir dir;
  struct Case {
    std::string text;
    std::string field;
    int line;
  };
  const Case cases[] = {
      {"preset: \"staff\"\nhbr { least_squares { pass_band_start_hz: 0.05 } }", "least_squares", 5},
      {"preset: \"staff\"\nnbr { fit_window { shape: KERNEL_WINDOW width_s: 3 } }", "fit_window",
       5},
      {"preset: \"staff\"\nnbr { fit_window { shape: HANN width_s: 100 } }", "fit_window", 5},
      {"preset: \"staff\"\nhbr { fit_window { kaiser_beta: 80 } }", "fit_window", 5},
      {"preset: \"caa\"\nhbr { tone_tracking: SLOPE fit: MEAN }", "tone_tracking", 5},
      {"preset: \"nonsense\"", "preset", 4},
  };
  for (const Case& c : cases) {
    try {
      loadDaemonConfig(configWith(dir, c.text));
      ADD_FAILURE() << "no error for " << c.text;
    } catch (const ConfigFileError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(c.field), std::string::npos) << what;
      EXPECT_NE(what.find("fix"), std::string::npos) << what;
      EXPECT_EQ(e.line(), c.line) << what;
    }
  }
}

// `staff tf-response` prints the kernels' response against 1/alpha: for the staff preset within
// 0.1 % from 1 Hz at HBR and the figures' lines; for caa the paper kernel's 1 % errors near 1 Hz.
TEST(StaffTfResponse, PrintsTheResponseAndFigures) {
  TempDir dir;
  for (const char* preset : {"staff", "caa"}) {
    const std::string out = dir.file(std::string(preset) + ".out"),
                      err = dir.file(std::string(preset) + ".err");
    ChildProcess p({kStaff, "tf-response", "--config", kSource + "/config/staffd.textproto", "--sc",
                    "2", "--rate", "hbr", "--preset", preset},
                   out, err);
    ASSERT_EQ(p.wait(60s), 0) << test::readFile(err);
    const std::string text = test::readFile(out);
    EXPECT_NE(text.find("noise gain"), std::string::npos) << text;
    EXPECT_NE(text.find("leakage below f_cut"), std::string::npos) << text;
    std::istringstream in(text);
    std::string line;
    double worstFrom1Hz = 0.0;
    int rows = 0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#' || line.rfind("frequency_hz", 0) == 0) continue;
      std::istringstream row(line);
      std::vector<double> v;
      for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
      ASSERT_EQ(v.size(), 7u) << line;
      ++rows;
      if (v[0] >= 1.0 && v[0] <= 0.9 * 225.0)
        for (int c = 0; c < 3; ++c) worstFrom1Hz = std::max(worstFrom1Hz, std::abs(v[1 + 2 * c]));
    }
    EXPECT_GT(rows, 30);
    if (std::string(preset) == "staff") {
      EXPECT_LT(worstFrom1Hz, 0.1) << text;
    } else {
      EXPECT_GT(worstFrom1Hz, 1.0) << text;
    }
  }
}

// --frame scs on the volts path: the sensor axes as the tables are, the DSS output's permutation
// undone (DSS x, y, z = SCS y, z, x with the default chain).
TEST(StaffCalibrate, ScsFrameIsTheSensorAxes) {
  TempDir dir;
  const std::string csv = dir.file("volts.csv");
  {
    std::ofstream out(csv);
    out << "t_s,x_v,y_v,z_v\n";
    const auto m = calibration::InstrumentModelParams::unit(core::BitRate::kNbr, 1, 0);
    for (int k = 0; k < 4000; ++k) {
      const double t = k / 25.0;
      double v[3];
      for (int c = 0; c < 3; ++c) {
        const double f = 1.0 + c, a = 0.5 * (c + 1);
        const auto h = calibration::instrumentResponse(m, f);
        v[c] = std::abs(h) * a * std::cos(2 * M_PI * f * t + std::arg(h));
      }
      out << t << "," << v[0] << "," << v[1] << "," << v[2] << "\n";
    }
  }
  const std::string prefix = kSource + "/config/transfer-functions/sc1_nbr";
  std::map<std::string, std::vector<std::array<double, 3>>> rows;
  for (const char* frame : {"scs", "dss"}) {
    const std::string out = dir.file(std::string(frame) + ".csv");
    ChildProcess p({kStaff, "calibrate", csv, "--volts-csv", "--rate-hz", "25", "--tables", prefix,
                    "--frame", frame, "--preset", "staff", "--out", out},
                   dir.file("c.out"), dir.file("c.err"));
    ASSERT_EQ(p.wait(60s), 0) << test::readFile(dir.file("c.err"));
    std::istringstream in(test::readFile(out));
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::vector<double> v;
      for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
      rows[frame].push_back({v[1], v[2], v[3]});
    }
  }
  ASSERT_EQ(rows["scs"].size(), 4000u);
  ASSERT_EQ(rows["dss"].size(), 4000u);
  double peak[3] = {0, 0, 0};
  for (std::size_t i = 1000; i < 3000; ++i) {
    EXPECT_EQ(rows["scs"][i][0], rows["dss"][i][2]);
    EXPECT_EQ(rows["scs"][i][1], rows["dss"][i][0]);
    EXPECT_EQ(rows["scs"][i][2], rows["dss"][i][1]);
    for (int c = 0; c < 3; ++c) peak[c] = std::max(peak[c], std::abs(rows["scs"][i][c]));
  }
  // Each sensor axis carries its own wave (0.5, 1, 1.5 nT).
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(peak[c], 0.5 * (c + 1), 0.01) << c;
}

}  // namespace
}  // namespace staff::transport
