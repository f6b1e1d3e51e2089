// FrameChainConfig: defaults of paper Sect. 5.3-5.5 and validation with fixes in the messages.
#include "frames/FrameChainConfig.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "core/Error.hpp"

namespace staff::frames {
namespace {

std::string format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

bool allFinite(const Eigen::Matrix3d& m) {
  return m.allFinite();
}

void requireProperRotation(const Eigen::Matrix3d& m, const char* field, const char* fix) {
  if (!allFinite(m)) throw core::ConfigError(field, "has a non-finite element", fix);
  const double orth = (m * m.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > kRotationConfigTolerance)
    throw core::ConfigError(field,
                            "is not orthonormal (|M M^T - I| reaches " + format(orth) + " > " +
                                format(kRotationConfigTolerance) + ")",
                            fix);
  const double det = m.determinant();
  if (std::abs(det - 1.0) > kRotationConfigTolerance)
    throw core::ConfigError(field,
                            "has determinant " + format(det) +
                                ", not +1 (a reflection would make the frame left-handed)",
                            fix);
}

}  // namespace

Eigen::Matrix3d defaultOssToDss() {
  Eigen::Matrix3d m;
  m << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return m;
}

Eigen::Matrix3d paperDssToBbs(double alphaRad) {
  const double c = std::cos(alphaRad), s = std::sin(alphaRad);
  Eigen::Matrix3d m;
  m << 0, 0, 1, c, -s, 0, s, c, 0;
  return m;
}

Eigen::Matrix3d defaultBbsToSrs() {
  Eigen::Matrix3d m;
  m << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return m;
}

void FrameChainConfig::validate() const {
  if (!allFinite(scsToOss))
    throw core::ConfigError(
        "frames.scs_to_oss", "has a non-finite element",
        "give the sensor orthogonalisation matrix, or the identity (paper 5.2)");
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double dev = std::abs(scsToOss(i, j) - (i == j ? 1.0 : 0.0));
      if (dev > kMaxScsToOssDeviation)
        throw core::ConfigError(
            "frames.scs_to_oss",
            "element (" + std::to_string(i) + "," + std::to_string(j) + ") = " +
                format(scsToOss(i, j)) + " is " + format(dev) + " from the identity (limit " +
                format(kMaxScsToOssDeviation) + "); it corrects a non-orthogonality of ~0.2 deg",
            "give a matrix close to the identity; axis permutations belong in frames.oss_to_dss");
    }
  }
  requireProperRotation(ossToDss, "frames.oss_to_dss",
                        "give a rotation (default [[0,1,0],[0,0,1],[1,0,0]], paper 5.3)");
  requireProperRotation(dssToBbs, "frames.dss_to_bbs",
                        "give a rotation (default paper 5.4 with alpha = 45 deg)");
  requireProperRotation(bbsToSrs, "frames.bbs_to_srs",
                        "give a rotation (default [[0,1,0],[0,0,1],[1,0,0]], paper 5.5)");
  if (!std::isfinite(phi0Rad))
    throw core::ConfigError("frames.phi0_rad", "is not finite",
                            "give the azimuth of SRS X at the sun pulse in radians (default 0)");
}

}  // namespace staff::frames
