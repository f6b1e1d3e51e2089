// The calibrations staffd runs with, built from a loaded DaemonConfig: every transfer-function
// table read and checked, every kernel designed, the calibration ids of the headers. The one
// validation path of the tables: `staffd --check-config` and the daemon's start both go through it
// (issue 19 item 6), so a table the daemon would refuse is refused by the check too.
#pragma once

#include <map>
#include <string>
#include <utility>

#include "calibration/CalibrationParams.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "config/DaemonConfig.hpp"
#include "core/BitRate.hpp"
#include "pipeline/SpacecraftPipeline.hpp"

namespace staff::transport {

struct DaemonCalibrations {
  std::map<int, pipeline::RateCalibrations> bySpacecraft;  // sc -> NBR and HBR calibrations
  std::map<int, std::pair<std::string, std::string>> ids;  // sc -> (NBR, HBR) rateCalibrationId
  std::string combinedId;  // every table and both rates' parameters: staff_build_info, Status
                           // headers, the journal
};

// Loads the tables of every configured spacecraft and designs the kernels (the table covers f_cut
// to Nyquist, ...). Throws ConfigFileError "FILE: transfer_functions.directory: table T: problem
// (fix)" for a missing, empty, header-only, malformed, non-finite, non-positive, unsorted or too
// short table, or a directory where a table should be.
DaemonCalibrations loadDaemonCalibrations(const DaemonConfig& config);

// The calibration id of one spacecraft and rate (staffd's message headers, `staff calibrate`'s
// product files, docs/topics.md): FNV-1a 64 (hex) of what that rate's calibration uses and nothing
// else: the rate's parameters (CalibrationParams::describe()), the spacecraft, the rate and every
// node of its three tables as loaded, after the configured corrections (FT_CORR, SC1 from the mean
// of SC2-4, power-line smoothing). A change to the other rate's tables or parameters, or to
// another spacecraft's tables, leaves it as it was (but SC1's tables from the mean follow SC2-4's).
std::string rateCalibrationId(const calibration::CalibrationParams& params,
                              const calibration::TransferFunctionSet& tables, int spacecraft,
                              core::BitRate rate);

// FNV-1a 64 (hex) of the settings that shape the messages of a run besides the calibration: the
// APID map, the tracker, the spacecraft frames, the high-pass and the output cadences, the science
// monitors. A journal restart continues a run only with the same value (docs/journal.md).
std::string pipelineId(const DaemonConfig& config);

}  // namespace staff::transport
