// Per-sample quality flags shared by every stage, and their names (docs/calibration.md lists them).
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace staff::core {

// Bit set carried with every vector sample from decoding to publication. Values are part of the
// interface (CSV and Protobuf carry them as integers): never renumber, only add.
enum QualityBit : std::uint32_t {
  kSlewLimited = 1u << 0,            // telemetry: a component's delta was at -2048 or +2047 (ICD 4)
  kAdcSaturated = 1u << 1,           // telemetry: a component's count was 0 or 65535 (ICD 4)
  kEdge = 1u << 2,                   // calibration: the kernel window reaches outside the segment
  kNoSpinFit = 1u << 3,              // calibration: the spin tone could not be fitted in the window
  kSpinPhaseExtrapolated = 1u << 4,  // frames: spin phase extrapolated beyond the last sun pulse
  kAttitudeMissing = 1u << 5,        // frames: no attitude known: no GSE for this sample
  kSpinPhaseSuspect = 1u << 6,  // frames: a sun pulse near this sample disagreed with the model
  kFlaggedInWindow = 1u << 7,   // calibration: a slew-limited or saturated input lies in the window
  kSlewLimitedX = 1u << 8,      // telemetry: per SCS component detail of kSlewLimited
  kSlewLimitedY = 1u << 9,
  kSlewLimitedZ = 1u << 10,
  kAdcSaturatedX = 1u << 11,  // telemetry: per SCS component detail of kAdcSaturated
  kAdcSaturatedY = 1u << 12,
  kAdcSaturatedZ = 1u << 13,
  kNoSpinModel = 1u << 14,       // frames: no sun pulse yet: no despin possible (SR2 not published)
  kGseHighPassEdge = 1u << 15,   // pipeline: the optional GSE high-pass reaches outside the segment
  kSpinToneChanging = 1u << 16,  // calibration: the spin tone (DC field) changes fast in the window
};

using QualityFlags = std::uint32_t;

// Flags that mark an input sample as not trustworthy (left out of the spin fit).
inline constexpr QualityFlags kBadInputMask = kSlewLimited | kAdcSaturated;

// Every bit with its name ("slew_limited", ...), lowest bit first: a new bit is added here too.
struct QualityFlagName {
  QualityFlags bit;
  const char* name;
};
std::span<const QualityFlagName> qualityFlagTable();

// "slew_limited|edge" style list of the set bits, for logs and CSV comments.
std::string qualityFlagNames(QualityFlags flags);

}  // namespace staff::core
