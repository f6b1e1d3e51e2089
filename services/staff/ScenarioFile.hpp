// Scenario files of `staff sim` (proto/staff/v1/scenario.proto, text format) to ScenarioSpec.
#pragma once

#include <string>

#include "simulation/ScenarioSpec.hpp"

namespace staff::cli {

// Reads, maps and validates a scenario. Any problem is a transport::ConfigFileError
// "FILE:LINE:COLUMN: field: problem (fix: ...)", the line being where the field (or the message
// holding it) was written.
simulation::ScenarioSpec loadScenario(const std::string& path);

}  // namespace staff::cli
