// calibration.nbr / calibration.hbr of the daemon configuration: CalibrationOverrides (proto) <->
// calibration::CalibrationParams, both directions from one table of fields.
#pragma once

#include "calibration/CalibrationParams.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {

// The fields set in `o` replace those of `p` (a preset); unset fields and enums left UNSPECIFIED
// keep the preset's value.
void applyCalibrationOverrides(const v1::CalibrationOverrides& o,
                               calibration::CalibrationParams& p);
// Every field of `p` written into `o` (the effective configuration); applying `o` to any preset
// gives `p` back.
void calibrationOverridesToProto(const calibration::CalibrationParams& p,
                                 v1::CalibrationOverrides* o);

}  // namespace staff::transport
