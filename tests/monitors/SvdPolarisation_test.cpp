// Tests of monitors/SvdPolarisation: exact matrices of single plane waves (circular, elliptical,
// linear), the conventions (sign of k, theta range, phi from the Sun projection, right/left about
// B0), waveforms through SpectralMatrix with noise, the PSD threshold and its counts.
#include "monitors/SvdPolarisation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>
#include <random>

#include "core/Error.hpp"
#include "monitors/SpectralMatrix.hpp"

namespace staff::monitors {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
using V3 = core::Vec3<core::frame::Sr2>;

// The plane-wave geometry of simulation::FieldModel: k at theta from b0, azimuth phi from the
// Sun's projection u (v = b0 x u); e1 in the (b0, k) plane, e2 = n x e1 with n = k (k . b0 >= 0).
struct Geometry {
  Eigen::Vector3d b0, sun, k, e1, e2;
};
Geometry waveGeometry(double thetaDeg, double phiDeg) {
  Geometry g;
  g.b0 = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  g.sun = Eigen::Vector3d(0.95, 0.1, 0.3).normalized();
  const Eigen::Vector3d u = (g.sun - g.sun.dot(g.b0) * g.b0).normalized();
  const Eigen::Vector3d v = g.b0.cross(u);
  g.k = std::cos(thetaDeg * kDeg) * g.b0 +
        std::sin(thetaDeg * kDeg) * (std::cos(phiDeg * kDeg) * u + std::sin(phiDeg * kDeg) * v);
  Eigen::Vector3d p = g.b0 - g.b0.dot(g.k) * g.k;
  if (p.norm() < 1e-9) p = u - u.dot(g.k) * g.k;
  g.e1 = p.normalized();
  g.e2 = g.k.cross(g.e1);
  return g;
}

PolarisationGeometry geometryOf(const Geometry& g) {
  return {V3(g.b0), V3(g.sun)};
}

// S = A A^H for B = Re[A e^{i w t}], A = a1 e1 - i s a2 e2 (s = +1 right-handed about b0).
Eigen::Matrix3cd planeWave(const Geometry& g, double a1, double a2, double s) {
  const std::complex<double> i(0.0, 1.0);
  const Eigen::Vector3cd a =
      a1 * g.e1.cast<std::complex<double>>() - i * s * a2 * g.e2.cast<std::complex<double>>();
  return a * a.adjoint();
}

TEST(SvdPolarisation, CircularRightHandWaveIsExact) {
  const Geometry g = waveGeometry(30.0, 40.0);
  const WaveParameters p = SvdPolarisation::analyse(planeWave(g, 1.0, 1.0, +1.0), geometryOf(g));
  ASSERT_TRUE(p.analysed);
  EXPECT_NEAR(p.planarity, 1.0, 1e-7);  // 1 - sqrt(w3/w1) with w3 at rounding: sqrt(1e-16)
  EXPECT_NEAR(p.ellipticity, 1.0, 1e-12);
  EXPECT_EQ(p.sense, PolarisationSense::kRight);
  EXPECT_NEAR(p.thetaKbDeg, 30.0, 1e-9);
  EXPECT_NEAR(p.phiDeg, 40.0, 1e-9);
  EXPECT_NEAR((p.k.v - g.k).norm(), 0.0, 1e-12);
  EXPECT_NEAR(p.psdTraceNt2PerHz, 2.0, 1e-15);
}

TEST(SvdPolarisation, LeftHandWaveHasTheOppositeSense) {
  const Geometry g = waveGeometry(30.0, -150.0);
  const WaveParameters p = SvdPolarisation::analyse(planeWave(g, 1.0, 1.0, -1.0), geometryOf(g));
  EXPECT_NEAR(p.ellipticity, -1.0, 1e-12);
  EXPECT_EQ(p.sense, PolarisationSense::kLeft);
  EXPECT_NEAR(p.thetaKbDeg, 30.0, 1e-9);
  EXPECT_NEAR(p.phiDeg, -150.0, 1e-9);
}

// Elliptical: |ellipticity| is the axis ratio a2 / a1 (Santolik et al. 2003: w2 / w1).
TEST(SvdPolarisation, EllipticityIsTheAxisRatio) {
  const Geometry g = waveGeometry(60.0, 100.0);
  for (double ratio : {0.0, 0.25, 0.5, 0.9}) {
    const WaveParameters p =
        SvdPolarisation::analyse(planeWave(g, 2.0, 2.0 * ratio, +1.0), geometryOf(g));
    EXPECT_NEAR(std::abs(p.ellipticity), ratio, 1e-12) << ratio;
    EXPECT_NEAR(p.planarity, 1.0, 1e-7);
    if (ratio > 0.0) {  // k is undetermined for a linear wave (any direction normal to the field)
      EXPECT_EQ(p.sense, PolarisationSense::kRight);
      EXPECT_NEAR(p.thetaKbDeg, 60.0, 1e-8);
      EXPECT_NEAR(p.phiDeg, 100.0, 1e-8);
    } else {
      EXPECT_EQ(p.sense, PolarisationSense::kUndetermined);
      EXPECT_NEAR(p.k.v.dot(g.e1), 0.0, 1e-12);  // still normal to the oscillation
    }
  }
}

// Conventions: k . B0 >= 0, so a wave along -B0 gives theta near 0, not 180; theta in [0, 90];
// reversing B0 reverses the sense (the field turns the same way in space) and keeps theta.
TEST(SvdPolarisation, ConventionsForKSignThetaPhiAndSense) {
  const Geometry g = waveGeometry(150.0, 20.0);  // k nearly anti-parallel to b0
  const Eigen::Matrix3cd s = planeWave(g, 1.0, 0.8, +1.0);
  const WaveParameters p = SvdPolarisation::analyse(s, geometryOf(g));
  EXPECT_NEAR(p.thetaKbDeg, 30.0, 1e-8);
  EXPECT_GE(p.k.v.dot(g.b0), 0.0);
  PolarisationGeometry flipped{V3(-g.b0), V3(g.sun)};
  const WaveParameters q = SvdPolarisation::analyse(s, flipped);
  EXPECT_NEAR(q.thetaKbDeg, p.thetaKbDeg, 1e-9);
  EXPECT_NEAR(q.ellipticity, -p.ellipticity, 1e-12);
  EXPECT_NE(q.sense, p.sense);
  // Without B0: no sense, no theta, no phi; k chosen with k_z >= 0; planarity and |ell| unchanged.
  const WaveParameters n = SvdPolarisation::analyse(s, PolarisationGeometry{});
  EXPECT_EQ(n.sense, PolarisationSense::kUndetermined);
  EXPECT_TRUE(std::isnan(n.thetaKbDeg) && std::isnan(n.phiDeg));
  EXPECT_GE(n.k.z(), 0.0);
  EXPECT_NEAR(n.ellipticity, std::abs(p.ellipticity), 1e-12);
  EXPECT_NEAR(n.planarity, p.planarity, 1e-12);
  // phi = 180 is reported as +180, never -180.
  const Geometry h = waveGeometry(45.0, 180.0);
  const WaveParameters r = SvdPolarisation::analyse(planeWave(h, 1.0, 1.0, 1.0), geometryOf(h));
  EXPECT_GT(r.phiDeg, 179.999);
  EXPECT_LE(r.phiDeg, 180.0);
}

// Waveforms: a right-hand wave at theta_kB = 30 deg plus isotropic noise, through SpectralMatrix
// (8 FFTs): the bounds at the wave's bin; then left-hand and linear.
TEST(SvdPolarisation, WaveformsThroughTheSpectralMatrix) {
  const double fs = 25.0, f = 3.0;
  for (int kind = 0; kind < 3; ++kind) {  // right, left, linear
    const Geometry g = waveGeometry(30.0, 75.0);
    SpectralMatrixConfig c;
    SpectralMatrix sm(c);
    std::mt19937 rng(7 + kind);
    std::normal_distribution<double> noise(0.0, 0.02);
    const double s = kind == 0 ? 1.0 : kind == 1 ? -1.0 : 0.0;
    std::vector<Sr2Sample> in(256 * 5);
    for (std::size_t j = 0; j < in.size(); ++j) {
      const double t = static_cast<double>(j) / fs, ph = 2 * kPi * f * t + 0.3;
      const Eigen::Vector3d b = 0.5 * (std::cos(ph) * g.e1 + s * std::sin(ph) * g.e2) +
                                Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      in[j].time = 536500869184000000 + static_cast<core::Tt2000Ns>(j) * 40'000'000;
      in[j].b = V3(b);
    }
    std::span<const Sr2Sample> rest(in);
    bool ready = false;
    while (!rest.empty() && !ready) {
      const auto r = sm.process(rest);
      rest = rest.subspan(r.consumed);
      ready = r.cellReady;
    }
    ASSERT_TRUE(ready && sm.cell().valid);
    SvdPolarisation svd({});
    std::vector<WaveParameters> out(static_cast<std::size_t>(sm.bins()));
    const auto res = svd.process(sm.cell().matrices, sm.cell().binHz, geometryOf(g), out);
    const WaveParameters& p = out[static_cast<std::size_t>(std::lround(f / sm.cell().binHz))];
    ASSERT_TRUE(p.analysed);
    std::printf(
        "kind %d: ellipticity %+.4f planarity %.4f theta %.2f phi %.2f (%zu analysed, %zu below)\n",
        kind, p.ellipticity, p.planarity, p.thetaKbDeg, p.phiDeg, res.analysed, res.belowThreshold);
    if (kind == 2) {
      EXPECT_LE(std::abs(p.ellipticity), 0.05);
      continue;
    }
    EXPECT_GE(s * p.ellipticity, 0.95);
    EXPECT_EQ(p.sense, kind == 0 ? PolarisationSense::kRight : PolarisationSense::kLeft);
    EXPECT_NEAR(p.thetaKbDeg, 30.0, 2.0);
    EXPECT_NEAR(p.phiDeg, 75.0, 2.0);
    EXPECT_GE(p.planarity, 0.9);
  }
}

// Bins below the trace threshold (and DC) are not analysed: NaN parameters, counted.
TEST(SvdPolarisation, ThresholdAndCounts) {
  const Geometry g = waveGeometry(30.0, 10.0);
  std::vector<Eigen::Matrix3cd> m = {planeWave(g, 1.0, 1.0, 1.0), planeWave(g, 1e-4, 1e-4, 1.0),
                                     planeWave(g, 1.0, 1.0, 1.0), planeWave(g, 1.0, 1.0, 1.0)};
  SvdPolarisationConfig c;
  c.minFrequencyHz = 0.25;
  SvdPolarisation svd(c);
  std::vector<WaveParameters> out(m.size());
  const auto r = svd.process(m, 0.1, geometryOf(g), out);
  EXPECT_EQ(r.outOfRange, 3u);  // DC, 0.1 and 0.2 Hz
  EXPECT_EQ(r.analysed, 1u);
  EXPECT_FALSE(out[1].analysed);
  EXPECT_TRUE(std::isnan(out[1].ellipticity));
  EXPECT_NEAR(out[3].frequencyHz, 0.3, 1e-15);
  c.minFrequencyHz = 0.0;
  SvdPolarisation svd2(c);
  const auto r2 = svd2.process(m, 0.1, geometryOf(g), out);
  EXPECT_EQ(r2.belowThreshold, 1u);  // trace 2e-8 < 1e-6
  EXPECT_EQ(r2.analysed, 2u);
  EXPECT_EQ(svd2.totals().analysed, 2u);
  c.minPsdNt2PerHz = -1.0;
  EXPECT_THROW(SvdPolarisation{c}, core::ConfigError);
}

}  // namespace
}  // namespace staff::monitors
