// The calibrations staffd runs with, built from a loaded DaemonConfig: every transfer-function
// table read and checked, every kernel designed, the calibration ids of the headers. The one
// validation path of the tables: `staffd --check-config` and the daemon's start both go through it
// (issue 19 item 6), so a table the daemon would refuse is refused by the check too.
#pragma once

#include <map>
#include <string>
#include <utility>

#include "config/DaemonConfig.hpp"
#include "pipeline/SpacecraftPipeline.hpp"

namespace staff::transport {

struct DaemonCalibrations {
  std::map<int, pipeline::RateCalibrations> bySpacecraft;  // sc -> NBR and HBR calibrations
  std::map<int, std::pair<std::string, std::string>> ids;  // sc -> (NBR, HBR) header calibration_id
  std::string combinedId;                                  // staff_build_info, Status headers
};

// Loads the tables of every configured spacecraft and designs the kernels (the table covers f_cut
// to Nyquist, ...). Throws ConfigFileError "FILE: transfer_functions.directory: table T: problem
// (fix)" for a missing, empty, header-only, malformed, non-finite, non-positive, unsorted or too
// short table, or a directory where a table should be.
DaemonCalibrations loadDaemonCalibrations(const DaemonConfig& config);

// FNV-1a 64 (hex) of the settings that shape the messages of a run besides the calibration: the
// APID map, the tracker, the spacecraft frames, the high-pass and the output cadences, the science
// monitors. A journal restart continues a run only with the same value (docs/journal.md).
std::string pipelineId(const DaemonConfig& config);

}  // namespace staff::transport
