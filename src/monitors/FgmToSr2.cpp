// FgmToSr2: FGM GSE vectors into SR2 through the attitude history, spin model and frame chain.
#include "monitors/FgmToSr2.hpp"

#include <cmath>

namespace staff::monitors {

const char* fgmVerdictName(FgmVerdict v) {
  switch (v) {
    case FgmVerdict::kOk:
      return "ok";
    case FgmVerdict::kInvalid:
      return "invalid";
    case FgmVerdict::kNoAttitude:
      return "no_attitude";
    case FgmVerdict::kNoSpinModel:
      return "no_spin_model";
  }
  return "unknown";
}

FgmSr2 fgmToSr2(const FgmVector& v, const FrameInputs& frames) {
  FgmSr2 out;
  out.time = v.time;
  if (!v.b.v.allFinite()) {
    out.verdict = FgmVerdict::kInvalid;
    return out;
  }
  const auto toGse = frames.attitude.sr2ToGse(v.time);
  if (!toGse) {
    out.verdict = FgmVerdict::kNoAttitude;
    return out;
  }
  out.b = toGse->inverse() * v.b;
  if (frames.chain.isSimplified()) {
    out.spinPlane = core::Vec3<core::frame::Sr2>(out.b.x(), out.b.y(), 0.0);
    return out;
  }
  const frames::SpinPhase ph = frames.spin.evaluate(v.time);
  if (ph.flags & core::kNoSpinModel) {
    out.verdict = FgmVerdict::kNoSpinModel;
    return out;
  }
  const auto dssToSr2 = frames.chain.dssToSr2(ph.phiRad);
  core::Vec3<core::frame::Dss> dss = dssToSr2.inverse() * out.b;
  dss.v.z() = 0.0;
  out.spinPlane = dssToSr2 * dss;
  return out;
}

std::optional<core::Vec3<core::frame::Sr2>> sunDirectionSr2(const frames::AttitudeHistory& attitude,
                                                            core::Tt2000Ns t) {
  const auto toGse = attitude.sr2ToGse(t);
  if (!toGse) return std::nullopt;
  return toGse->inverse() * core::Vec3<core::frame::Gse>(1.0, 0.0, 0.0);
}

}  // namespace staff::monitors
