// FgmToSr2: FGM vectors (ICD 10, GSE) into SR2 with the pipeline's own frames objects, and the part
// of each in STAFF's spin plane, as the STAFF spin-plane DC field sees it (paper 9.2, ICD 9).
#pragma once

#include <cstdint>
#include <optional>

#include "core/QualityFlags.hpp"
#include "core/Vec3.hpp"
#include "frames/AttitudeHistory.hpp"
#include "frames/FrameChain.hpp"
#include "frames/SpinPhaseModel.hpp"
#include "monitors/MonitorTypes.hpp"

namespace staff::monitors {

// The spacecraft's frame state, owned by its pipeline (or, in tests, built from the same packets):
// the attitude history (SR2 -> GSE, ICD 9), the spin phase model from the sun pulses and the frame
// chain. Read only; none of them is re-derived here.
struct FrameInputs {
  const frames::AttitudeHistory& attitude;
  const frames::SpinPhaseModel& spin;
  const frames::FrameChain& chain;
};

enum class FgmVerdict : std::uint8_t {
  kOk,
  kInvalid,      // a NaN component: FGM flagged the vector (ICD 10)
  kNoAttitude,   // no spin axis known at its time (AttitudeHistory::sr2ToGse: nullopt)
  kNoSpinModel,  // the chain is not a Z rotation and no spin phase is known at its time
};
const char* fgmVerdictName(FgmVerdict v);

struct FgmSr2 {
  core::Tt2000Ns time = 0;
  FgmVerdict verdict = FgmVerdict::kOk;
  core::Vec3<core::frame::Sr2> b;          // the whole vector in SR2
  core::Vec3<core::frame::Sr2> spinPlane;  // its projection on the DSS X-Y plane, in SR2 (z ~ 0)
};

// B_SR2 = R(t)^T B_GSE with R = AttitudeHistory::sr2ToGse(t) (the SR2 axes in GSE). STAFF's DC
// field is the spin tone of the DSS X and Y sensors despun (pipeline: DSS z set to 0, then
// dssToSr2(phi)), so the comparable FGM part is D (P D^T B_SR2) with D =
// FrameChain::dssToSr2(phi(t)) and P the projection on DSS X-Y. When DSS_to_SRS is a rotation about
// Z (FrameChain::isSimplified(), the paper's geometry), D^T keeps SR2 Z and that is just (Bx, By,
// 0) in SR2, for any phi: the spin phase is not needed. Otherwise phi comes from
// SpinPhaseModel::evaluate(t).
FgmSr2 fgmToSr2(const FgmVector& v, const FrameInputs& frames);

// The spacecraft-Sun direction in SR2 at t (GSE +X: the Earth-Sun line, parallax neglected), the
// azimuth reference of SvdPolarisation (paper Fig. 16); nullopt without an attitude.
std::optional<core::Vec3<core::frame::Sr2>> sunDirectionSr2(const frames::AttitudeHistory& attitude,
                                                            core::Tt2000Ns t);

}  // namespace staff::monitors
