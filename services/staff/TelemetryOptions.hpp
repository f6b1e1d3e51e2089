// Command-line options shared by the subcommands that read packets (--apid, --reorder-window,
// --time-step-confirm, --max-skipped-fraction) and their common wrong-input check.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "common/Args.hpp"
#include "telemetry/ApidMap.hpp"
#include "telemetry/RawInputCheck.hpp"
#include "telemetry/StreamTracker.hpp"

namespace staff::cli {

// --sc N: the one spacecraft to process, or nullopt (every spacecraft of the input).
std::optional<int> spacecraftOption(const Args& args);
// --apid APID=SC:KIND (repeatable) or the default map.
telemetry::ApidMap apidMapFromArgs(const Args& args);
// --reorder-window N, --time-step-confirm N.
telemetry::TrackerConfig trackerConfigFromArgs(const Args& args);
// --max-skipped-fraction F (default 0.1), --allow-cut-ends (the command must declare both).
telemetry::RawInputPolicy rawInputPolicyFromArgs(const Args& args);
// Before opening: "staff COMMAND: PATH: is a directory ..." on stderr and false for a path that
// cannot be a raw packet file.
bool rawInputPathUsable(const std::string& command, const std::string& path);
// After reading `path` to its end: "staff COMMAND: PATH: <what is wrong, what it looks like>" on
// stderr and false when it was wrong input (telemetry::rawInputProblem); `validPackets`: the
// packets the command's decoder accepted.
bool rawInputAcceptable(const std::string& command, const std::string& path,
                        const telemetry::RawFileReader& reader, std::uint64_t validPackets,
                        const telemetry::RawInputPolicy& policy);

}  // namespace staff::cli
