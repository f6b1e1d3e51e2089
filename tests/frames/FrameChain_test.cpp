// Tests of frames/FrameChain: properties of the chain (ICD 9) and the paper 5.9 simplification.
#include "frames/FrameChain.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "core/Error.hpp"

namespace staff::frames {
namespace {

using core::Transform;
using core::Vec3;
namespace frame = core::frame;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kPi = std::numbers::pi;

// Orthonormal with det +1 to a few ulps: a product of k rotations accumulates about k * 3 eps.
template <class To, class From>
::testing::AssertionResult properToUlps(const Transform<To, From>& t, double ulps = 16) {
  if (t.isProperRotation(ulps * kEps)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << From::kName << " -> " << To::kName << " is not a proper rotation:\n"
         << t.matrix();
}

// A rotation by a small random angle about a random axis (for misalignments).
Eigen::Matrix3d smallRotation(std::mt19937_64& rng, double maxAngleRad) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-maxAngleRad, maxAngleRad);
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return Eigen::AngleAxisd(u(rng), axis).toRotationMatrix();
}

// A configuration with every matrix away from its default (general path only).
FrameChainConfig misalignedConfig(std::mt19937_64& rng) {
  FrameChainConfig c;
  const double deg = kPi / 180.0;
  c.scsToOss = Eigen::Matrix3d::Identity();
  c.scsToOss(0, 1) = 0.2 * deg;  // non-orthogonal sensor (paper 3.1)
  c.scsToOss(2, 1) = -0.15 * deg;
  c.scsToOss(1, 1) = 1.003;
  c.ossToDss = smallRotation(rng, 0.5 * deg) * c.ossToDss;
  c.dssToBbs = smallRotation(rng, 0.5 * deg) * c.dssToBbs;
  c.bbsToSrs = smallRotation(rng, 0.5 * deg) * c.bbsToSrs;  // spin-axis tilt (paper 5.5)
  c.phi0Rad = 0.3;
  return c;
}

TEST(FrameChain, DefaultsTakeTheSimplifiedPathWithAlpha45) {
  const FrameChain chain{FrameChainConfig{}};
  ASSERT_TRUE(chain.isSimplified());
  EXPECT_NEAR(*chain.alphaRad(), kPi / 4, 2 * kEps);
}

TEST(FrameChain, GeneralAndSimplifiedPathsAgree) {
  const FrameChain chain{FrameChainConfig{}};
  std::mt19937_64 rng(20240401);
  std::uniform_real_distribution<double> phi(0.0, 2 * kPi);
  for (int i = 0; i < 1000; ++i) {
    const double p = phi(rng);
    const Eigen::Matrix3d g = chain.scsToSr2(p, ChainPath::kGeneral).matrix();
    const Eigen::Matrix3d s = chain.scsToSr2(p, ChainPath::kSimplified).matrix();
    ASSERT_LE((g - s).cwiseAbs().maxCoeff(), 1e-12) << "phi = " << p;
    EXPECT_EQ(chain.scsToSr2(p).matrix(), s);  // the default choice is the simplified path
  }
}

TEST(FrameChain, SimplifiedPathIsRzOfPsiTimesDss) {
  // Paper 5.9 in ICD 9 form: SR2 = Rz(phi + alpha) * DSS. A DSS vector along X points at
  // azimuth psi in SR2; Z is unchanged.
  const FrameChain chain{FrameChainConfig{}};
  const double phi = 1.2;
  const Vec3<frame::Sr2> x = chain.dssToSr2(phi) * Vec3<frame::Dss>(1, 0, 0);
  EXPECT_NEAR(std::atan2(x.y(), x.x()), phi + kPi / 4, 4 * kEps);
  const Vec3<frame::Sr2> z = chain.dssToSr2(phi) * Vec3<frame::Dss>(0, 0, 1);
  EXPECT_EQ(z.v, Eigen::Vector3d::UnitZ());
}

TEST(FrameChain, EveryRotationIsProper) {
  std::mt19937_64 rng(7);
  for (const FrameChainConfig& c : {FrameChainConfig{}, misalignedConfig(rng)}) {
    const FrameChain chain(c);
    EXPECT_TRUE(properToUlps(chain.ossToDss()));
    EXPECT_TRUE(properToUlps(chain.dssToBbs()));
    EXPECT_TRUE(properToUlps(chain.bbsToSrs()));
    EXPECT_TRUE(properToUlps(chain.dssToSrs()));
    EXPECT_TRUE(properToUlps(FrameChain::sr2ToIsr2()));
    std::uniform_real_distribution<double> phi(-10.0, 10.0);
    for (int i = 0; i < 100; ++i) {
      const double p = phi(rng);
      EXPECT_TRUE(properToUlps(FrameChain::srsToSr2(p)));
      EXPECT_TRUE(properToUlps(chain.dssToSr2(p)));
      EXPECT_TRUE(properToUlps(chain.dssToSr2(p, ChainPath::kGeneral)));
    }
  }
  // With the default (orthogonal) SCS_to_OSS the whole chain is a rotation too.
  const FrameChain chain{FrameChainConfig{}};
  EXPECT_TRUE(properToUlps(chain.scsToDss()));
  EXPECT_TRUE(properToUlps(chain.scsToSr2(0.7)));
}

TEST(FrameChain, DespinAfterSpinIsIdentity) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> phi(0.0, 2 * kPi);
  std::normal_distribution<double> b(0.0, 50.0);
  for (const FrameChainConfig& c : {FrameChainConfig{}, misalignedConfig(rng)}) {
    const FrameChain chain(c);
    for (int i = 0; i < 200; ++i) {
      const double p = phi(rng);
      const auto spin = FrameChain::srsToSr2(p).inverse();  // SR2 -> SRS
      EXPECT_LE(((FrameChain::srsToSr2(p) * spin).matrix() - Eigen::Matrix3d::Identity())
                    .cwiseAbs()
                    .maxCoeff(),
                4 * kEps);
      // A field vector through SCS -> SR2 and back (SCS_to_OSS may be non-orthogonal: its
      // condition number is ~1, so the round trip keeps a few ulps of |B|).
      const Vec3<frame::Scs> v(b(rng), b(rng), b(rng));
      const Vec3<frame::Scs> back = chain.scsToSr2(p).inverse() * (chain.scsToSr2(p) * v);
      EXPECT_LE((back - v).norm(), 32 * kEps * v.norm());
    }
  }
}

TEST(FrameChain, Isr2TwiceIsSr2) {
  const auto flip = FrameChain::sr2ToIsr2();
  EXPECT_EQ(flip.matrix(), Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix());
  EXPECT_EQ((FrameChain::isr2ToSr2() * flip).matrix(), Eigen::Matrix3d::Identity());
  const Vec3<frame::Sr2> b(3.0, -4.0, 12.0);
  const Vec3<frame::Isr2> i = flip * b;
  EXPECT_EQ(i.v, Eigen::Vector3d(3.0, 4.0, -12.0));
  EXPECT_EQ((FrameChain::isr2ToSr2() * i).v, b.v);
}

TEST(FrameChain, PaperPrintedSrsToSr2IsAnImproperRotation) {
  // Paper 5.6 prints [[sin t, cos t, 0], [cos t, -sin t, 0], [0, 0, 1]]: determinant -1. It is the
  // proper Rz(t) followed by an exchange of the output X and Y axes, and equally
  // Rz(pi/2 - t) * diag(1, -1, 1); the ICD's proper Rz(phi) is used instead (docs/frames.md).
  Eigen::Matrix3d swapXy;
  swapXy << 0, 1, 0, 1, 0, 0, 0, 0, 1;
  for (double t : {0.0, 0.4, 2.5, -1.3}) {
    Eigen::Matrix3d paper;
    paper << std::sin(t), std::cos(t), 0, std::cos(t), -std::sin(t), 0, 0, 0, 1;
    EXPECT_NEAR(paper.determinant(), -1.0, 4 * kEps);
    const Eigen::Matrix3d asProper =
        core::rotationZ(kPi / 2 - t) * Eigen::Vector3d(1, -1, 1).asDiagonal().toDenseMatrix();
    EXPECT_LE((paper - asProper).cwiseAbs().maxCoeff(), 4 * kEps);
    EXPECT_EQ(paper, swapXy * FrameChain::srsToSr2(t).matrix());
    EXPECT_NEAR(FrameChain::srsToSr2(t).matrix().determinant(), 1.0, 4 * kEps);
  }
}

TEST(FrameChain, MisalignedChainUsesTheGeneralPath) {
  std::mt19937_64 rng(3);
  const FrameChainConfig c = misalignedConfig(rng);
  const FrameChain chain(c);
  EXPECT_FALSE(chain.isSimplified());
  const double phi = 2.0;
  // The general path is the plain product of the configured matrices.
  const Eigen::Matrix3d expected =
      core::rotationZ(phi) * c.bbsToSrs * c.dssToBbs * c.ossToDss * c.scsToOss;
  EXPECT_LE((chain.scsToSr2(phi).matrix() - expected).cwiseAbs().maxCoeff(), 16 * kEps);
  EXPECT_EQ(chain.phi0Rad(), 0.3);
}

TEST(FrameChain, ARotationAboutZOnlyStillSimplifies) {
  // Any alpha, and any SCS_to_DSS: the simplification concerns DSS -> SR2 only.
  FrameChainConfig c;
  c.dssToBbs = paperDssToBbs(0.3);
  c.scsToOss(0, 2) = 0.002;
  const FrameChain chain(c);
  ASSERT_TRUE(chain.isSimplified());
  EXPECT_NEAR(*chain.alphaRad(), 0.3, 4 * kEps);
  for (double phi : {0.0, 1.0, 5.0}) {
    EXPECT_LE((chain.scsToSr2(phi, ChainPath::kGeneral).matrix() -
               chain.scsToSr2(phi, ChainPath::kSimplified).matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12);
  }
}

TEST(FrameChain, TypedRotationsAreMadeExactlyOrthonormal) {
  FrameChainConfig c;
  c.dssToBbs = ((c.dssToBbs * 1e10).array().round() / 1e10).matrix();
  const FrameChain chain(c);
  EXPECT_TRUE(properToUlps(chain.dssToBbs(), 4));
  // The nearest rotation moves the typed matrix by no more than its rounding (5e-11).
  EXPECT_LE((chain.dssToBbs().matrix() - c.dssToBbs).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(FrameChain, ConstructorValidates) {
  FrameChainConfig c;
  c.bbsToSrs(2, 2) = 0.5;
  EXPECT_THROW(FrameChain{c}, core::ConfigError);
}

TEST(FrameChainDeathTest, SimplifiedPathNeedsAZRotation) {
  std::mt19937_64 rng(5);
  const FrameChain chain(misalignedConfig(rng));
  EXPECT_DEATH(chain.dssToSr2(0.0, ChainPath::kSimplified), "simplified path");
}

}  // namespace
}  // namespace staff::frames
