// Shared setup for the calibrator tests: model tables and a Calibration per rate and preset.
#pragma once

#include <memory>

#include "calibration/Calibration.hpp"
#include "calibration/InstrumentModel.hpp"
#include "calibration/TestSignals.hpp"

namespace staff::calibration::testing {

inline std::array<TransferFunction, 3> modelTables(const std::array<InstrumentModelParams, 3>& m) {
  return {modelTable(m[0], modelFrequencies(m[0], 0.01, 300.0), "model x"),
          modelTable(m[1], modelFrequencies(m[1], 0.01, 300.0), "model y"),
          modelTable(m[2], modelFrequencies(m[2], 0.01, 300.0), "model z")};
}

inline std::shared_ptr<const Calibration> makeCalibration(
    const CalibrationParams& p, core::BitRate rate, const std::array<InstrumentModelParams, 3>& m) {
  return std::make_shared<const Calibration>(p, static_cast<double>(core::sampleRateHz(rate)),
                                             modelTables(m));
}

}  // namespace staff::calibration::testing
