// Command-line options shared by the subcommands that read packets (--apid, --reorder-window,
// --time-step-confirm).
#pragma once

#include "common/Args.hpp"
#include "telemetry/ApidMap.hpp"
#include "telemetry/StreamTracker.hpp"

namespace staff::cli {

// --apid APID=SC:KIND (repeatable) or the default map.
telemetry::ApidMap apidMapFromArgs(const Args& args);
// --reorder-window N, --time-step-confirm N.
telemetry::TrackerConfig trackerConfigFromArgs(const Args& args);

}  // namespace staff::cli
