// Tests of core/Vec3: frame-tagged maps compose, invert, and Rz follows ICD 9.
#include "core/Vec3.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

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

TEST(Vec3, Mul3GivesTheBitsOfEigensProduct) {
  // mul3 writes out Eigen's association; where the association matters (values of mixed signs
  // and magnitudes 1e-3 .. 1e3, where the sums round differently in another order) the bits are
  // those of m * v. A different Eigen, or vectorisation, that changed the order fails here.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), e(-3.0, 3.0);
  int differentOrderWouldDiffer = 0;
  for (int i = 0; i < 200'000; ++i) {
    Eigen::Matrix3d m;
    Eigen::Vector3d v;
    for (int k = 0; k < 9; ++k) m(k) = u(rng) * std::pow(10.0, e(rng));
    for (int k = 0; k < 3; ++k) v(k) = u(rng) * std::pow(10.0, e(rng));
    const Eigen::Vector3d a = m * v, b = mul3(m, v);
    ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * 3), 0) << "case " << i;
    differentOrderWouldDiffer += (m(2, 0) * v(0) + m(2, 1) * v(1) + m(2, 2) * v(2)) != a(2);
  }
  EXPECT_GT(differentOrderWouldDiffer, 1000);  // the cases test the order, not only the products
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
