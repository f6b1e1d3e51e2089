// Sr2ToGse: SR2 axes from the spin axis and the Earth-Sun line (ICD 9).
#include "frames/Sr2ToGse.hpp"

#include <cmath>

namespace staff::frames {

std::optional<core::Transform<core::frame::Gse, core::frame::Sr2>> sr2ToGse(
    const core::Vec3<core::frame::Gse>& spinAxis) {
  const double norm = spinAxis.v.norm();
  if (!std::isfinite(norm) || norm == 0.0) return std::nullopt;
  const Eigen::Vector3d z = spinAxis.v / norm;
  const Eigen::Vector3d sxS = z.cross(Eigen::Vector3d::UnitX());
  const double sine = sxS.norm();
  if (sine < kMinSpinSunSine) return std::nullopt;
  const Eigen::Vector3d y = sxS / sine;
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d m;
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = z;
  return core::Transform<core::frame::Gse, core::frame::Sr2>(m);
}

}  // namespace staff::frames
