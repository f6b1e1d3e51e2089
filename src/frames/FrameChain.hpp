// FrameChain: the rotation chain SCS -> OSS -> DSS -> BBS -> SRS -> SR2 -> ISR2 (paper
// Sect. 5.1-5.9, ICD 9).
#pragma once

#include <optional>

#include "core/Vec3.hpp"
#include "frames/FrameChainConfig.hpp"

namespace staff::frames {

// Which way DSS -> SR2 is computed. kGeneral multiplies every matrix of the chain; kSimplified
// is paper Sect. 5.9, the single rotation Rz(psi) with psi = phi + alpha, available only when
// BBS_to_SRS * DSS_to_BBS is a rotation about Z (isSimplified()).
enum class ChainPath { kGeneral, kSimplified };

// The fixed part of the chain for one spacecraft, and the spin-phase dependent part on request.
// Stores the validated matrices (configured rotations replaced by their nearest rotation, a change
// of at most the 1e-9 validation tolerance) and their fixed products; immutable after
// construction, so one instance may be shared between threads.
class FrameChain {
 public:
  // Validates the configuration (throws core::ConfigError).
  explicit FrameChain(const FrameChainConfig& config);

  using ScsToOss = core::Transform<core::frame::Oss, core::frame::Scs>;
  using OssToDss = core::Transform<core::frame::Dss, core::frame::Oss>;
  using DssToBbs = core::Transform<core::frame::Bbs, core::frame::Dss>;
  using BbsToSrs = core::Transform<core::frame::Srs, core::frame::Bbs>;
  using ScsToDss = core::Transform<core::frame::Dss, core::frame::Scs>;
  using DssToSrs = core::Transform<core::frame::Srs, core::frame::Dss>;
  using SrsToSr2 = core::Transform<core::frame::Sr2, core::frame::Srs>;
  using DssToSr2 = core::Transform<core::frame::Sr2, core::frame::Dss>;
  using ScsToSr2 = core::Transform<core::frame::Sr2, core::frame::Scs>;
  using Sr2ToIsr2 = core::Transform<core::frame::Isr2, core::frame::Sr2>;
  using Isr2ToSr2 = core::Transform<core::frame::Sr2, core::frame::Isr2>;

  const ScsToOss& scsToOss() const { return scsToOss_; }
  const OssToDss& ossToDss() const { return ossToDss_; }
  const DssToBbs& dssToBbs() const { return dssToBbs_; }
  const BbsToSrs& bbsToSrs() const { return bbsToSrs_; }
  // OSS_to_DSS * SCS_to_OSS: constant, a general matrix when SCS_to_OSS is not orthogonal.
  const ScsToDss& scsToDss() const { return scsToDss_; }
  // BBS_to_SRS * DSS_to_BBS: constant, a proper rotation (paper 5.9 default Rz(alpha)).
  const DssToSrs& dssToSrs() const { return dssToSrs_; }
  // ICD 9 phi0: the spin phase model reports phi = phi0 at each sun pulse.
  double phi0Rad() const { return phi0Rad_; }

  // alpha when DSS_to_SRS is a rotation about Z (elements off the Z block within
  // kZRotationTolerance of 0 and 1), so that the simplified path applies; nullopt otherwise.
  std::optional<double> alphaRad() const { return alphaRad_; }
  bool isSimplified() const { return alphaRad_.has_value(); }

  // SRS_to_SR2 = Rz(phi), phi the ICD 9 spin phase (azimuth in SR2 of SRS X). A proper rotation:
  // the paper's printed Sect. 5.6 matrix has determinant -1 and is not used (docs/frames.md).
  static SrsToSr2 srsToSr2(double phiRad);
  // DSS -> SR2 at spin phase phi: Rz(phi) * DSS_to_SRS, or Rz(phi + alpha) (paper 5.9) when
  // isSimplified(). The two-argument form chooses the path; kSimplified requires isSimplified().
  DssToSr2 dssToSr2(double phiRad) const;
  DssToSr2 dssToSr2(double phiRad, ChainPath path) const;
  // SCS -> SR2 at spin phase phi: dssToSr2(phi) * SCS_to_DSS.
  ScsToSr2 scsToSr2(double phiRad) const;
  ScsToSr2 scsToSr2(double phiRad, ChainPath path) const;
  // ISR2 = diag(1, -1, -1) * SR2 (paper 5.8); the map is its own inverse.
  static Sr2ToIsr2 sr2ToIsr2();
  static Isr2ToSr2 isr2ToSr2();

 private:
  ScsToOss scsToOss_;               // paper 5.2, as configured
  OssToDss ossToDss_;               // paper 5.3, nearest rotation to the configured matrix
  DssToBbs dssToBbs_;               // paper 5.4, nearest rotation
  BbsToSrs bbsToSrs_;               // paper 5.5, nearest rotation
  ScsToDss scsToDss_;               // ossToDss_ * scsToOss_
  DssToSrs dssToSrs_;               // bbsToSrs_ * dssToBbs_
  double phi0Rad_ = 0.0;            // ICD 9 phi0
  std::optional<double> alphaRad_;  // angle of dssToSrs_ about Z when it is a Z rotation
};

// How far DSS_to_SRS may be from a pure Z rotation, element-wise, for the simplified path: keeps
// the two paths within 1e-12 of each other (the 1e-13 difference plus rounding).
inline constexpr double kZRotationTolerance = 1e-13;

}  // namespace staff::frames
