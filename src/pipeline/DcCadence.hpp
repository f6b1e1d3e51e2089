// Which samples carry the spin-plane DC field at a cadence (the dc.sr2 topic and the dc_* variables
// of product files): one code path for live and batch.
#pragma once

#include <cstdint>

#include "pipeline/PipelineTypes.hpp"

namespace staff::pipeline {

// Selects the first sample at or after each multiple of the cadence in TT2000 (so that two runs
// over overlapping inputs select the same samples), among those with a DC field (finite). Stores
// the next multiple due. Not thread-safe.
class DcCadence {
 public:
  explicit DcCadence(double cadenceS);
  // True when `s` is the DC sample of its cadence slot. Samples come in time order.
  bool take(const CalibratedSample& s);

 private:
  std::int64_t cadenceNs_;   // > 0
  core::Tt2000Ns next_ = 0;  // take the first sample at/after this
  bool haveNext_ = false;    // next_ is set (after the first sample)
};

}  // namespace staff::pipeline
