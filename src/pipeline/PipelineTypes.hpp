// What a spacecraft pipeline produces: calibrated samples in every frame, and events.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/BitRate.hpp"
#include "core/QualityFlags.hpp"
#include "core/Time.hpp"
#include "core/Vec3.hpp"
#include "telemetry/StreamTracker.hpp"

namespace staff::pipeline {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One calibrated vector sample (paper 6.3.2 steps 3-6). Values a step could not produce are NaN
// and the flags say why (kNoSpinModel: no SR2/GSE; kNoSpinFit: no DC field; kAttitudeMissing: no
// GSE).
struct CalibratedSample {
  std::uint64_t sampleIndex = 0;  // counts every decoded sample of this spacecraft since start
  core::Tt2000Ns time = 0;
  core::BitRate rate = core::BitRate::kNbr;
  std::uint32_t segment = 0;
  core::Vec3<core::frame::Scs> bScs;   // step 3: nT, spinning sensor frame, without DC
  core::Vec3<core::frame::Dss> bDss;   // step 3 in DSS
  core::Vec3<core::frame::Sr2> bSr2;   // step 4: despun, without DC
  core::Vec3<core::frame::Sr2> dcSr2;  // spin-plane DC field (x, y; z = 0); add for step 5
  core::Vec3<core::frame::Gse> bGse;   // step 6 from step 4 (without DC)
  core::Vec3<core::frame::Gse>
      dcGse;                   // the spin-plane DC field rotated like bGse (add for GSE with DC)
  double spinPhaseRad = kNaN;  // despin phase phi (ICD 9)
  double spinPeriodS = kNaN;
  double thetaRad = kNaN;  // spin-axis misalignment estimate (paper 5.5)
  core::QualityFlags flags = 0;

  double bPerpNt() const { return std::hypot(dcSr2.x(), dcSr2.y()); }
  double dcPhaseRad() const { return std::atan2(dcSr2.y(), dcSr2.x()); }
};

enum class EventKind : std::uint8_t {
  kSegmentStart,
  kSegmentEnd,
  kModeChange,  // NBR <-> HBR
  kAttitudeUpdate,
  kSunPulseRejected,  // a pulse that disagreed with the spin model (or out of order / invalid)
  kSpinModelStart,    // first accepted pulse
};
const char* eventKindName(EventKind k);

struct PipelineEvent {
  EventKind kind = EventKind::kSegmentStart;
  core::Tt2000Ns time = 0;
  std::uint32_t segment = 0;
  core::BitRate rate = core::BitRate::kNbr;
  core::BitRate previousRate = core::BitRate::kNbr;
  std::optional<telemetry::SegmentStart> start;  // kSegmentStart: why, and what is missing
  std::uint64_t samples = 0;                     // kSegmentEnd: samples in the segment
  std::uint64_t firstSampleIndex = 0;            // kSegmentStart/End: first sample of the segment
  double raDeg = 0.0, decDeg = 0.0;              // kAttitudeUpdate
  std::string reason;                            // verdict or segment-start reason
};

struct PipelineOutput {
  std::vector<CalibratedSample> samples;
  std::vector<PipelineEvent> events;
  void clear() {
    samples.clear();
    events.clear();
  }
};

}  // namespace staff::pipeline
