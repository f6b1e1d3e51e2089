// `staff monitors --out X.nc`: the science monitors' results as a netCDF-4 file of their own
// (docs/science-monitors.md, "Batch netCDF"), beside the calibrated product of `staff calibrate`
// (which it does not touch): the cross-calibration DC estimates and band comparisons, the
// polarisation cells (every bin's PSD trace and the SVD parameters) and the noise intervals with
// their lines, each along its own record dimension, through products::ArchiveFile.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "monitors/MonitorStage.hpp"
#include "products/ArchiveFile.hpp"

namespace staff::cli {

class MonitorsNetcdf {
 public:
  // Defines every variable (the bins of a cell and the noise bands from `config`).
  MonitorsNetcdf(const std::string& path, const monitors::MonitorStageConfig& config,
                 std::vector<products::Attribute> globals);
  // Appends the records of one output.
  void append(const monitors::MonitorStageOutput& out);
  // The run summary as global attributes (statistics per window) and the file completed.
  void close(const monitors::MonitorStage& stage);

 private:
  std::unique_ptr<products::ArchiveFile> file_;
  std::size_t bins_, noiseBands_;
  std::vector<std::size_t> ids_;  // variable ids by the order of kVariables
};

}  // namespace staff::cli
