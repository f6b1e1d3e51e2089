// Names of quality flags.
#include "core/QualityFlags.hpp"

#include <array>
#include <utility>

namespace staff::core {

std::span<const QualityFlagName> qualityFlagTable() {
  static constexpr std::array<QualityFlagName, 16> kNames{{
      {kSlewLimited, "slew_limited"},
      {kAdcSaturated, "adc_saturated"},
      {kEdge, "edge"},
      {kNoSpinFit, "no_spin_fit"},
      {kSpinPhaseExtrapolated, "spin_phase_extrapolated"},
      {kAttitudeMissing, "attitude_missing"},
      {kSpinPhaseSuspect, "spin_phase_suspect"},
      {kFlaggedInWindow, "flagged_in_window"},
      {kSlewLimitedX, "slew_limited_x"},
      {kSlewLimitedY, "slew_limited_y"},
      {kSlewLimitedZ, "slew_limited_z"},
      {kAdcSaturatedX, "adc_saturated_x"},
      {kAdcSaturatedY, "adc_saturated_y"},
      {kAdcSaturatedZ, "adc_saturated_z"},
      {kNoSpinModel, "no_spin_model"},
      {kGseHighPassEdge, "gse_high_pass_edge"},
  }};
  return kNames;
}

std::string qualityFlagNames(QualityFlags flags) {
  std::string out;
  for (const auto& [bit, name] : qualityFlagTable()) {
    if ((flags & bit) != 0) {
      if (!out.empty()) out += '|';
      out += name;
    }
  }
  return out;
}

}  // namespace staff::core
