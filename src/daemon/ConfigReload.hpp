// SIGHUP: what of a re-read configuration a running staffd can apply (the calibration: tables and
// settings, from each spacecraft's next segment start) and what it cannot (everything else).
#pragma once

#include <string>
#include <vector>

#include "config/DaemonConfig.hpp"

namespace staff::transport {

// The settings of `next` that differ from `running` and cannot change while staffd runs: the
// top-level sections of config.proto (inputs, output, metrics, journal, queues, tracker,
// spacecraft, ...) but transfer_functions and calibration, and calibration.gse_high_pass_hz
// (it shapes the pipeline). Compared on the effective configurations (defaults filled in), so
// writing out a default is no change. Names in the order of config.proto.
std::vector<std::string> settingsNotLive(const DaemonConfig& running, const DaemonConfig& next);

}  // namespace staff::transport
