// Topic names of the published stream (docs/topics.md): staff.sc{N}.wf.sr2, ..., staff.status.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace staff::transport {

// What a topic carries, from its suffix.
enum class TopicKind {
  kWaveformSr2,
  kWaveformGse,
  kDcSr2,
  kSpectraSr2,
  kEvent,
  kStatus,
  kUnknown,
  kXcal,   // staff.sc{N}.xcal: STAFF-FGM cross-calibration (docs/science-monitors.md)
  kWaves,  // staff.sc{N}.waves: SVD polarisation per time-frequency cell
  kNoise,  // staff.sc{N}.noise: noise floor against the sensitivity curve
};

inline constexpr std::string_view kStatusTopic = "staff.status";

// "staff.sc{N}.{suffix}" with suffix one of "wf.sr2", "wf.gse", "dc.sr2", "spectra.sr2", "event",
// and the science monitors' "xcal", "waves", "noise".
std::string spacecraftTopic(int spacecraft, std::string_view suffix);
// Every topic the daemon publishes for spacecraft 1..maxSpacecraft, and staff.status.
std::vector<std::string> standardTopics(int maxSpacecraft = 4);
// The topics whose last value is re-sent to late joiners: staff.status and staff.sc{N}.dc.sr2.
std::vector<std::string> defaultRetainedTopics(int maxSpacecraft = 4);

TopicKind topicKind(std::string_view topic);
// The spacecraft of "staff.sc{N}...." topics; 0 for staff.status and unknown topics.
int topicSpacecraft(std::string_view topic);

}  // namespace staff::transport
