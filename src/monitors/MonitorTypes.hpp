// What the science monitors take in: calibrated SR2 samples, STAFF spin-plane DC estimates and FGM
// vectors (ICD 10), as plain values (no pipeline or transport types: the wiring maps onto them).
#pragma once

#include <cstdint>

#include "core/QualityFlags.hpp"
#include "core/Time.hpp"
#include "core/Vec3.hpp"

namespace staff::monitors {

// One calibrated STAFF vector sample in SR2 (paper 6.3.2 step 4, the `wf.sr2` topic: no DC field
// added). NaN components or a rejected flag make it invalid for the stage that reads it.
struct Sr2Sample {
  core::Tt2000Ns time = 0;
  core::Vec3<core::frame::Sr2> b;  // nT
  core::QualityFlags flags = 0;
};

// One STAFF spin-plane DC field estimate (the `dc.sr2` topic; ICD 9 "Spin-plane DC field"): the
// spin tone of the sample's calibration window despun into SR2 (paper 9.3.1).
struct StaffDcEstimate {
  core::Tt2000Ns time = 0;
  double bxSr2Nt = 0.0;
  double bySr2Nt = 0.0;
  double spinPeriodS = 0.0;      // spin period from the sun pulses at that time
  core::QualityFlags flags = 0;  // the sample's quality bits (docs/calibration.md 8)
};

// One FGM vector (ICD 10): GSE, nT, as the fluxgate's own ground chain delivers it. A NaN component
// marks a vector FGM flagged as invalid: it is not used.
struct FgmVector {
  core::Tt2000Ns time = 0;
  core::Vec3<core::frame::Gse> b;
};

}  // namespace staff::monitors
