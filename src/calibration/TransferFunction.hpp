// Complex transfer function alpha(f) of one SCS component in V/nT, from a table (paper Sect. 3).
#pragma once

#include <complex>
#include <string>
#include <vector>

namespace staff::calibration {

// How a table is read between (and beyond) its nodes.
enum class Interpolation {
  // CAA: linear in log10(f) of ln(gain) and of the unwrapped phase; clamped to the end nodes
  // outside the table.
  kLogGainPhase,
  // THEMIS (SPEDAS thm_cal_scm): the complex value linear in f, clamped at the table's ends.
  kLinearComplex,
};

struct TransferFunctionNode {
  double frequencyHz = 0.0;
  double gainVPerNt = 0.0;  // |alpha|, > 0
  double phaseDeg = 0.0;    // arg alpha, unwrapped (no jumps above 180 deg between nodes)
};

// A table of alpha(f) at ascending frequencies. alpha(-f) = conj(alpha(f)).
class TransferFunction {
 public:
  TransferFunction() = default;
  // Nodes must be ascending in frequency, positive frequency and gain; throws core::ConfigError
  // naming `source` otherwise. Phases are unwrapped on construction.
  TransferFunction(std::vector<TransferFunctionNode> nodes, std::string source);

  // Reads CSV with header `frequency_hz,gain_v_per_nt,phase_deg` (lines starting with '#' are
  // comments). Throws core::ConfigError naming the file and line for any defect.
  static TransferFunction load(const std::string& path);
  // Writes the same format, with optional comment lines first.
  void save(const std::string& path, const std::vector<std::string>& comments = {}) const;

  std::complex<double> evaluate(double frequencyHz,
                                Interpolation mode = Interpolation::kLogGainPhase) const;

  // Throws core::ConfigError naming the source and the missing range unless the table covers
  // [fMinHz, fMaxHz].
  void requireCoverage(double fMinHz, double fMaxHz) const;

  const std::vector<TransferFunctionNode>& nodes() const { return nodes_; }
  const std::string& source() const { return source_; }
  bool empty() const { return nodes_.empty(); }

 private:
  std::vector<TransferFunctionNode> nodes_;  // ascending frequency, unwrapped phase
  std::string source_;                       // file name or description, for messages
};

// Paper Sect. 3.2: FT_CORR(f) = 1.1 (1 + j f/85) / (1 + j f/102).
std::complex<double> ftCorr(double frequencyHz);

// How FT_CORR is applied to a table. The paper says the SC2-4 transfer functions "are corrected by
// this formula"; the project reads that as multiplying alpha (kMultiply, the default) and keeps the
// other reading available (docs/calibration.md, "FT_CORR").
enum class FtCorrMode { kMultiply, kDivide };

// The table with each node's alpha multiplied (or divided) by FT_CORR at that node.
TransferFunction applyFtCorr(const TransferFunction& tf, FtCorrMode mode);

// Complex mean of several tables (paper 3.2: SC1 = mean of corrected SC2-4), on the union of their
// node frequencies inside the common range.
TransferFunction complexMean(const std::vector<TransferFunction>& tfs, std::string source);

// Paper Fig. 5: nodes within +-halfWidthHz of each given power-line frequency are replaced by the
// interpolation (kLogGainPhase) between the nearest nodes outside that band.
TransferFunction smoothAround(const TransferFunction& tf, const std::vector<double>& frequenciesHz,
                              double halfWidthHz);

}  // namespace staff::calibration
