// GeiToGseInterpolator: exact nodes from GeiToGse, normalised quaternion interpolation between.
#include "frames/GeiToGseInterpolator.hpp"

#include "core/Error.hpp"
#include "frames/GeiToGse.hpp"

namespace staff::frames {
namespace {

core::Tt2000Ns floorDiv(core::Tt2000Ns a, core::Tt2000Ns b) {
  core::Tt2000Ns q = a / b;
  if (a % b != 0 && a < 0) --q;
  return q;
}

}  // namespace

GeiToGseInterpolator::GeiToGseInterpolator(core::Tt2000Ns nodeSpacingNs)
    : spacingNs_(nodeSpacingNs) {
  STAFF_ASSERT(nodeSpacingNs >= 0, "node spacing must not be negative");
}

core::Transform<core::frame::Gse, core::frame::GeiJ2000> GeiToGseInterpolator::at(
    core::Tt2000Ns t) {
  if (spacingNs_ == 0) return GeiToGse(t).geiJ2000ToGse();
  const core::Tt2000Ns node0 = floorDiv(t, spacingNs_) * spacingNs_;
  if (!haveNodes_ || node0 != node0_) {
    if (haveNodes_ && node0 == node0_ + spacingNs_) {
      q0_ = q1_;  // the stream moved on by one node: keep the one already computed
    } else {
      q0_ = Eigen::Quaterniond(GeiToGse(node0).geiJ2000ToGse().matrix());
    }
    q1_ = Eigen::Quaterniond(GeiToGse(node0 + spacingNs_).geiJ2000ToGse().matrix());
    if (q0_.dot(q1_) < 0.0) q1_.coeffs() = -q1_.coeffs();
    node0_ = node0;
    haveNodes_ = true;
  }
  const double u = static_cast<double>(t - node0_) / static_cast<double>(spacingNs_);
  Eigen::Quaterniond q;
  q.coeffs() = ((1.0 - u) * q0_.coeffs() + u * q1_.coeffs()).normalized();
  return core::Transform<core::frame::Gse, core::frame::GeiJ2000>(q.toRotationMatrix());
}

}  // namespace staff::frames
