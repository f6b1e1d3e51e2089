// Tests of core/Vec3: frame-tagged maps compose, invert, and Rz follows ICD 9.
#include "core/Vec3.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace staff::core {
namespace {

using frame::Dss;
using frame::Sr2;
using frame::Srs;

TEST(Vec3, RotationZIsActiveAndProper) {
  const Transform<Sr2, Srs> r(rotationZ(std::numbers::pi / 2));
  const Vec3<Sr2> v = r * Vec3<Srs>(1, 0, 0);
  EXPECT_NEAR(v.x(), 0.0, 1e-15);
  EXPECT_NEAR(v.y(), 1.0, 1e-15);  // active: X rotates towards +Y
  EXPECT_TRUE(r.isProperRotation());
}

TEST(Vec3, ComposeAndInverse) {
  const Transform<Srs, Dss> a(rotationZ(0.3));
  const Transform<Sr2, Srs> b(rotationZ(1.1));
  const Transform<Sr2, Dss> ab = b * a;
  const Vec3<Dss> x(0.2, -0.7, 1.3);
  const Vec3<Dss> back = ab.inverse() * (ab * x);
  EXPECT_NEAR((back - x).norm(), 0.0, 1e-15);
  EXPECT_NEAR((ab.matrix() - rotationZ(1.4)).norm(), 0.0, 1e-15);
  Eigen::Matrix3d skew = Eigen::Matrix3d::Identity();
  skew(0, 1) = 0.01;  // not orthogonal: the general inverse is used
  const Transform<Srs, Dss> s(skew);
  EXPECT_FALSE(s.isProperRotation());
  EXPECT_NEAR((s.inverse() * (s * x) - x).norm(), 0.0, 1e-14);
}

}  // namespace
}  // namespace staff::core
