// FrameChain: fixed products of the chain, and the spin-phase dependent SRS -> SR2 rotation.
#include "frames/FrameChain.hpp"

#include <cmath>
#include <limits>

#include "core/Error.hpp"

namespace staff::frames {
namespace {

// The proper rotation nearest to m (polar decomposition U V^T of m = U S V^T). m has passed
// validation (orthonormal to 1e-9, det +1), so this moves no element by more than ~1e-9; an m
// already orthonormal to a few ulps is returned unchanged so that exact defaults stay exact.
Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& m) {
  constexpr double kExact = 4 * std::numeric_limits<double>::epsilon();
  if ((m * m.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= kExact &&
      std::abs(m.determinant() - 1.0) <= kExact)
    return m;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  STAFF_ASSERT(r.determinant() > 0.0, "validated rotation has a positive determinant");
  return r;
}

std::optional<double> zRotationAngle(const Eigen::Matrix3d& m) {
  const bool offBlockZero =
      std::abs(m(0, 2)) <= kZRotationTolerance && std::abs(m(1, 2)) <= kZRotationTolerance &&
      std::abs(m(2, 0)) <= kZRotationTolerance && std::abs(m(2, 1)) <= kZRotationTolerance &&
      std::abs(m(2, 2) - 1.0) <= kZRotationTolerance;
  if (!offBlockZero) return std::nullopt;
  return std::atan2(m(1, 0), m(0, 0));
}

}  // namespace

FrameChain::FrameChain(const FrameChainConfig& config) {
  config.validate();
  scsToOss_ = ScsToOss(config.scsToOss);
  ossToDss_ = OssToDss(nearestRotation(config.ossToDss));
  dssToBbs_ = DssToBbs(nearestRotation(config.dssToBbs));
  bbsToSrs_ = BbsToSrs(nearestRotation(config.bbsToSrs));
  scsToDss_ = ossToDss_ * scsToOss_;
  dssToSrs_ = bbsToSrs_ * dssToBbs_;
  phi0Rad_ = config.phi0Rad;
  alphaRad_ = zRotationAngle(dssToSrs_.matrix());
}

FrameChain::SrsToSr2 FrameChain::srsToSr2(double phiRad) {
  return SrsToSr2(core::rotationZ(phiRad));
}

FrameChain::DssToSr2 FrameChain::dssToSr2(double phiRad) const {
  return dssToSr2(phiRad, isSimplified() ? ChainPath::kSimplified : ChainPath::kGeneral);
}

FrameChain::DssToSr2 FrameChain::dssToSr2(double phiRad, ChainPath path) const {
  if (path == ChainPath::kSimplified) {
    STAFF_ASSERT(isSimplified(), "the simplified path needs DSS_to_SRS to be a Z rotation");
    // Paper 5.9: SR2 = Rz(psi) * DSS with psi = phi + alpha (ICD 9).
    return DssToSr2(core::rotationZ(phiRad + *alphaRad_));
  }
  return srsToSr2(phiRad) * dssToSrs_;
}

FrameChain::ScsToSr2 FrameChain::scsToSr2(double phiRad) const {
  return dssToSr2(phiRad) * scsToDss_;
}

FrameChain::ScsToSr2 FrameChain::scsToSr2(double phiRad, ChainPath path) const {
  return dssToSr2(phiRad, path) * scsToDss_;
}

FrameChain::Sr2ToIsr2 FrameChain::sr2ToIsr2() {
  return Sr2ToIsr2(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal().toDenseMatrix());
}

FrameChain::Isr2ToSr2 FrameChain::isr2ToSr2() {
  return Isr2ToSr2(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal().toDenseMatrix());
}

}  // namespace staff::frames
