// Tests of frames/FrameChainConfig: the paper's default matrices (Sect. 5.2-5.5) and validation.
#include "frames/FrameChainConfig.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/Error.hpp"
#include "core/Vec3.hpp"

namespace staff::frames {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// The field a validation error names, or "" when the configuration is accepted.
std::string rejectedField(const FrameChainConfig& c) {
  try {
    c.validate();
  } catch (const core::ConfigError& e) {
    EXPECT_FALSE(e.fix().empty());
    return e.field();
  }
  return "";
}

TEST(FrameChainConfig, DefaultsAreValid) {
  EXPECT_EQ(rejectedField(FrameChainConfig{}), "");
}

TEST(FrameChainConfig, PaperMatricesMultiplyToRz45) {
  // Paper 5.9 states [BBS_to_SRS][DSS_to_BBS] = Rz(alpha); the printed 5.4 and 5.5 matrices do
  // give it (a few ulps from the cos/sin of 45 deg).
  const FrameChainConfig c;
  const Eigen::Matrix3d product = c.bbsToSrs * c.dssToBbs;
  EXPECT_LE((product - core::rotationZ(std::numbers::pi / 4)).cwiseAbs().maxCoeff(), 2 * kEps);
  EXPECT_DOUBLE_EQ(c.dssToBbs.determinant(), 1.0);
  EXPECT_DOUBLE_EQ(c.bbsToSrs.determinant(), 1.0);
}

TEST(FrameChainConfig, DefaultAxesMatchThePaperText) {
  const FrameChainConfig c;
  // Paper 5.3 as its matrix reads (ICD 9): the DSS components (x, y, z) are the OSS components
  // (y, z, x), so the OSS X axis (along the spin axis) is DSS Z, OSS Y is DSS X, OSS Z is DSS Y.
  EXPECT_EQ(c.ossToDss * Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(2, 3, 1));
  EXPECT_EQ(c.ossToDss * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(c.ossToDss * Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX());
  EXPECT_EQ(c.ossToDss * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY());
  // Paper 5.4: Z_DSS = X_BBS; paper 5.5: X_BBS (the spin axis) becomes Z_SRS.
  EXPECT_EQ(c.dssToBbs * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX());
  EXPECT_EQ(c.bbsToSrs * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(c.scsToOss, Eigen::Matrix3d::Identity());
  EXPECT_EQ(c.phi0Rad, 0.0);
}

TEST(FrameChainConfig, AcceptsSmallSensorNonOrthogonality) {
  FrameChainConfig c;
  const double skew = 0.2 * std::numbers::pi / 180.0;  // paper 3.1: ~0.2 deg
  c.scsToOss(0, 1) = std::sin(skew);
  c.scsToOss(2, 0) = -std::sin(skew);
  c.scsToOss(1, 1) = 1.01;  // a 1% gain difference
  EXPECT_EQ(rejectedField(c), "");
}

TEST(FrameChainConfig, AcceptsRotationsTypedToTenDigits) {
  FrameChainConfig c;
  c.dssToBbs =
      ((c.dssToBbs * 1e10).array().round() / 1e10).matrix();  // 0.7071067812 for cos 45 deg
  EXPECT_EQ(rejectedField(c), "");
}

TEST(FrameChainConfig, RejectsNamingTheField) {
  {
    FrameChainConfig c;
    c.scsToOss = defaultOssToDss();  // a permutation put in the wrong matrix
    EXPECT_EQ(rejectedField(c), "frames.scs_to_oss");
  }
  {
    FrameChainConfig c;
    c.scsToOss(1, 2) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(rejectedField(c), "frames.scs_to_oss");
  }
  {
    FrameChainConfig c;
    c.ossToDss(0, 1) = 1.001;  // not orthonormal
    EXPECT_EQ(rejectedField(c), "frames.oss_to_dss");
  }
  {
    FrameChainConfig c;
    c.dssToBbs.row(1) *= -1.0;  // orthonormal, determinant -1
    EXPECT_EQ(rejectedField(c), "frames.dss_to_bbs");
  }
  {
    FrameChainConfig c;
    c.bbsToSrs *= 2.0;
    EXPECT_EQ(rejectedField(c), "frames.bbs_to_srs");
  }
  {
    FrameChainConfig c;
    c.phi0Rad = std::numeric_limits<double>::infinity();
    EXPECT_EQ(rejectedField(c), "frames.phi0_rad");
  }
}

TEST(FrameChainConfig, RejectsTheLimitJustBeyondTolerance) {
  FrameChainConfig c;
  c.ossToDss(0, 1) = 1.0 + 10 * kRotationConfigTolerance;
  EXPECT_EQ(rejectedField(c), "frames.oss_to_dss");
  c.ossToDss(0, 1) = 1.0 + 0.1 * kRotationConfigTolerance;
  EXPECT_EQ(rejectedField(c), "");
  FrameChainConfig d;
  d.scsToOss(0, 0) = 1.0 + 1.01 * kMaxScsToOssDeviation;
  EXPECT_EQ(rejectedField(d), "frames.scs_to_oss");
}

}  // namespace
}  // namespace staff::frames
