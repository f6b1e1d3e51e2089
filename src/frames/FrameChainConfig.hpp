// FrameChainConfig: per-spacecraft matrices of paper Sect. 5.2-5.5 and the sun-pulse azimuth.
#pragma once

#include <Eigen/Dense>
#include <numbers>

namespace staff::frames {

// Paper Sect. 5.4: angle alpha from the DSS to the SRS axes in the spin plane (STAFF: 45 deg).
inline constexpr double kDefaultAlphaRad = std::numbers::pi / 4.0;

// OSS_to_DSS of paper Sect. 5.3: DSS components (x, y, z) = OSS components (y, z, x).
Eigen::Matrix3d defaultOssToDss();
// DSS_to_BBS of paper Sect. 5.4 with alpha: [[0, 0, 1], [cos a, -sin a, 0], [sin a, cos a, 0]].
Eigen::Matrix3d paperDssToBbs(double alphaRad);
// BBS_to_SRS of paper Sect. 5.5 (circular permutation): [[0, 1, 0], [0, 0, 1], [1, 0, 0]].
Eigen::Matrix3d defaultBbsToSrs();

// One spacecraft's frame geometry (ICD 9). A plain aggregate; call validate() before use.
// The defaults are the paper's: BBS_to_SRS * DSS_to_BBS = Rz(45 deg) exactly as printed
// (Sect. 5.4 and 5.5 multiply to Sect. 5.9's Rz(alpha); docs/frames.md shows the product).
struct FrameChainConfig {
  Eigen::Matrix3d scsToOss = Eigen::Matrix3d::Identity();      // paper 5.2; may be non-orthogonal
  Eigen::Matrix3d ossToDss = defaultOssToDss();                // paper 5.3; proper rotation
  Eigen::Matrix3d dssToBbs = paperDssToBbs(kDefaultAlphaRad);  // paper 5.4; proper rotation
  Eigen::Matrix3d bbsToSrs = defaultBbsToSrs();                // paper 5.5; proper rotation
  // ICD 9 phi0: azimuth in SR2 of SRS X at the sun pulse (minus the sensor's azimuth in SRS).
  double phi0Rad = 0.0;

  // Throws core::ConfigError naming the field ("frames.oss_to_dss", ...) and the fix when a value
  // cannot be used: a matrix that must be a rotation is not orthonormal to 1e-9 or has det -1;
  // SCS_to_OSS is not finite or not near the identity (each element within
  // kMaxScsToOssDeviation, which also makes it invertible); phi0 is not finite.
  void validate() const;
};

// Largest |SCS_to_OSS - I| element accepted: the matrix corrects sensor non-orthogonality of a
// fraction of a degree (paper 5.2: ~0.2 deg) and small gain differences, not axis permutations.
// With every element of E = SCS_to_OSS - I below 0.1, ||E||_2 <= 0.3, so I + E is invertible.
inline constexpr double kMaxScsToOssDeviation = 0.1;
// Orthonormality and determinant tolerance for configured rotations (about 10 typed digits).
inline constexpr double kRotationConfigTolerance = 1e-9;

}  // namespace staff::frames
