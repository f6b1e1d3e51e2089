// The transfer functions of every spacecraft, rate and SCS component, read from a directory of
// tables named sc{N}_{nbr|hbr}_{x|y|z}.csv, with the corrections of paper Sect. 3.2 applied.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "calibration/CalibrationParams.hpp"
#include "calibration/TransferFunction.hpp"
#include "core/BitRate.hpp"

namespace staff::calibration {

struct TransferFunctionConfig {
  std::string directory = "config/transfer-functions";
  // FT_CORR on SC2-4 (paper 3.2). Off by default: the shipped model tables are final tables.
  bool ftCorr = false;
  FtCorrMode ftCorrMode = FtCorrMode::kMultiply;
  // SC1 = complex mean of the (corrected) SC2-4 tables (paper 3.2); needs the SC2-4 files.
  bool sc1FromMean = false;
  // Smoothing around power-line frequencies (paper Fig. 5), e.g. {50, 150} Hz; empty = off.
  std::vector<double> powerLineHz;
  double powerLineHalfWidthHz = 2.0;

  void validate() const;  // throws core::ConfigError naming the field
};

// Table file name for a spacecraft (1-4), rate and SCS axis (0-2).
std::string tableFileName(int spacecraft, core::BitRate rate, int axis);

class TransferFunctionSet {
 public:
  // Loads the tables of the given spacecraft (both rates), applying the configured corrections.
  // Throws core::ConfigError naming the file for a missing or malformed table.
  static TransferFunctionSet load(const TransferFunctionConfig& config,
                                  const std::vector<int>& spacecraft);

  const std::array<TransferFunction, 3>& get(int spacecraft, core::BitRate rate) const;
  bool has(int spacecraft, core::BitRate rate) const;
  // FNV-1a 64 of every node of every table and the corrections: changes when any value changes.
  std::uint64_t fingerprint() const { return fingerprint_; }

 private:
  std::map<std::pair<int, int>, std::array<TransferFunction, 3>> tables_;  // (sc, rate) -> x, y, z
  std::uint64_t fingerprint_ = 0;
};

// FNV-1a 64 over bytes, continuing from `h`.
std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 0xcbf29ce484222325ULL);
// 16 lower-case hex digits.
std::string hex64(std::uint64_t v);

}  // namespace staff::calibration
