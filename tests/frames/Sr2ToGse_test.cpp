// Tests of frames/Sr2ToGse: the ICD 9 construction of the SR2 axes in GSE, and frame-type safety.
#include "frames/Sr2ToGse.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "frames/FrameChain.hpp"

namespace staff::frames {
namespace {

using core::Transform;
using core::Vec3;
namespace frame = core::frame;

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Mixing frames does not compile: a map applies only to vectors of its source frame, and only
// vectors of one frame add.
template <class T, class V>
concept Applies = requires(T t, V v) {
  t* v;
};
template <class A, class B>
concept Adds = requires(A a, B b) {
  a + b;
};
static_assert(Applies<Transform<frame::Gse, frame::Sr2>, Vec3<frame::Sr2>>);
static_assert(!Applies<Transform<frame::Gse, frame::Sr2>, Vec3<frame::Gse>>);
static_assert(!Applies<Transform<frame::Gse, frame::Sr2>, Vec3<frame::Isr2>>);
static_assert(!Applies<Transform<frame::Gse, frame::Sr2>, Transform<frame::Gse, frame::Sr2>>);
static_assert(Adds<Vec3<frame::Gse>, Vec3<frame::Gse>>);
static_assert(!Adds<Vec3<frame::Gse>, Vec3<frame::Sr2>>);

TEST(Sr2ToGse, SpinAxisAtTheNorthEclipticPoleGivesIdentity) {
  const auto m = sr2ToGse(Vec3<frame::Gse>(0, 0, 1));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->matrix(), Eigen::Matrix3d::Identity());
}

TEST(Sr2ToGse, SpinAxisAtTheSouthEclipticPoleMakesIsr2EqualGse) {
  // Paper 5.8: for Cluster the spin axis points near -Z_GSE, so ISR2 approximates GSE.
  const auto m = sr2ToGse(Vec3<frame::Gse>(0, 0, -1));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->matrix(), Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix());
  const Transform<frame::Gse, frame::Isr2> isr2ToGse = *m * FrameChain::isr2ToSr2();
  EXPECT_EQ(isr2ToGse.matrix(), Eigen::Matrix3d::Identity());
}

TEST(Sr2ToGse, MatchesTheIcdDefinitionForRandomAxes) {
  // ICD 9 in words: Z along the spin axis, X in the plane of Z and the Earth-Sun line on the Sun
  // side, Y = Z x X. Built here the other way round (X by Gram-Schmidt of S against Z).
  std::mt19937_64 rng(1992);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d s(n(rng), n(rng), n(rng));
    const auto m = sr2ToGse(Vec3<frame::Gse>(s));
    ASSERT_TRUE(m.has_value());
    const Eigen::Vector3d z = s.normalized();
    const Eigen::Vector3d sun = Eigen::Vector3d::UnitX();
    const Eigen::Vector3d x = (sun - sun.dot(z) * z).normalized();
    const Eigen::Vector3d y = z.cross(x);
    // Error of the unit vectors: a few ulps divided by sin(angle to the Sun line).
    const double sine = z.cross(sun).norm();
    const double tol = 16 * kEps / sine;
    EXPECT_LE((m->matrix().col(0) - x).norm(), tol);
    EXPECT_LE((m->matrix().col(1) - y).norm(), tol);
    EXPECT_LE((m->matrix().col(2) - z).norm(), 4 * kEps);
    EXPECT_GT(m->matrix().col(0).x(), 0.0);  // Sun side
    EXPECT_TRUE(m->isProperRotation(16 * kEps));
    // B_GSE = [X Y Z] B_SR2: the SR2 unit vectors land on the axes.
    const Vec3<frame::Gse> zAxis = *m * Vec3<frame::Sr2>(0, 0, 1);
    EXPECT_LE((zAxis.v - z).norm(), 4 * kEps);
  }
}

TEST(Sr2ToGse, UndefinedAlongTheSunLine) {
  EXPECT_FALSE(sr2ToGse(Vec3<frame::Gse>(1, 0, 0)).has_value());
  EXPECT_FALSE(sr2ToGse(Vec3<frame::Gse>(-3, 0, 0)).has_value());
  EXPECT_FALSE(sr2ToGse(Vec3<frame::Gse>(0, 0, 0)).has_value());
  EXPECT_FALSE(sr2ToGse(Vec3<frame::Gse>(0, std::nan(""), 1)).has_value());
  const double inside = 0.5 * kMinSpinSunSine, outside = 2 * kMinSpinSunSine;
  EXPECT_FALSE(sr2ToGse(Vec3<frame::Gse>(1, inside, 0)).has_value());
  EXPECT_TRUE(sr2ToGse(Vec3<frame::Gse>(1, 0, outside)).has_value());
}

}  // namespace
}  // namespace staff::frames
