// calibration.nbr / .hbr both ways from one table (src/config/CalibrationOverrides.hpp): what is
// written back (the effective configuration) reads to the same parameters from any preset.
#include "config/CalibrationOverrides.hpp"

#include <gtest/gtest.h>

#include <string>

namespace staff::transport {
namespace {

using calibration::CalibrationParams;

std::string written(const CalibrationParams& p) {
  v1::CalibrationOverrides o;
  calibrationOverridesToProto(p, &o);
  return o.SerializeAsString();
}

// p -> proto -> applied to `base` -> proto: the same octets (every field of p round-trips).
void expectRoundTrip(const CalibrationParams& p, const CalibrationParams& base) {
  v1::CalibrationOverrides o;
  calibrationOverridesToProto(p, &o);
  CalibrationParams q = base;
  applyCalibrationOverrides(o, q);
  EXPECT_EQ(written(q), written(p)) << o.ShortDebugString();
}

TEST(CalibrationOverrides, EveryPresetRoundTripsOntoEveryOtherPreset) {
  for (const char* from : {"caa", "themis", "staff"})
    for (const char* onto : {"caa", "themis", "staff"})
      for (const auto rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
        SCOPED_TRACE(std::string(from) + " onto " + onto);
        expectRoundTrip(CalibrationParams::preset(from, rate),
                        CalibrationParams::preset(onto, rate));
      }
}

TEST(CalibrationOverrides, NonDefaultEnumsAndLeastSquaresRoundTrip) {
  CalibrationParams p = CalibrationParams::preset("caa", core::BitRate::kHbr);
  p.window.kind = calibration::WindowKind::kHamming;
  p.fit = calibration::FitModel::kNone;
  p.fitWeights = calibration::FitWeights::kUniform;
  p.interpolation = calibration::Interpolation::kLinearComplex;
  p.kernelDesign = calibration::KernelDesign::kLeastSquares;
  p.leastSquares.gridDensity = 5;
  p.leastSquares.stopBandWeight = 3.5;
  p.toneTracking = calibration::ToneTracking::kSlope;
  p.toneTrackingStride = 5;
  p.fitWindow.kind = calibration::FitWindowKind::kKaiser;
  p.fitWindow.widthSpinPeriods = 2.0;
  p.fitWindow.kaiserBeta = 7.0;
  p.nkern = 2048;
  expectRoundTrip(p, CalibrationParams::preset("themis", core::BitRate::kHbr));
  v1::CalibrationOverrides o;
  calibrationOverridesToProto(p, &o);
  EXPECT_EQ(o.window(), v1::HAMMING);
  EXPECT_EQ(o.fit_window().shape(), v1::FitWindowConfig::KAISER);
  EXPECT_EQ(o.least_squares().grid_density(), 5);
  EXPECT_EQ(o.tone_tracking_stride(), 5);
}

TEST(CalibrationOverrides, UnsetFieldsKeepThePreset) {
  const CalibrationParams base = CalibrationParams::preset("themis", core::BitRate::kNbr);
  CalibrationParams q = base;
  applyCalibrationOverrides(v1::CalibrationOverrides{}, q);
  EXPECT_EQ(written(q), written(base));
  v1::CalibrationOverrides o;
  o.set_nshift(8);
  applyCalibrationOverrides(o, q);
  EXPECT_EQ(q.nshift, 8);
  EXPECT_EQ(q.nkern, base.nkern);
}

}  // namespace
}  // namespace staff::transport
