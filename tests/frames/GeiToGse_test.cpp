// Tests of frames/GeiToGse: ERFA route against an independent Hapgood (1992, 1995) route.
#include "frames/GeiToGse.hpp"

#include <erfa.h>
#include <erfam.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

#include "frames/AttitudeHistory.hpp"

namespace staff::frames {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;
constexpr double kEps = std::numeric_limits<double>::epsilon();

// ---- The independent route, written here from the papers (no ERFA) --------------------------
// Hapgood (1992, Planet. Space Sci. 40, 711) rotation matrices <theta, axis>: a rotation of the
// coordinate axes by theta (the transpose of the active rotation).
Eigen::Matrix3d axesAboutX(double a) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a);
  return m;
}
Eigen::Matrix3d axesAboutY(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a);
  return m;
}
Eigen::Matrix3d axesAboutZ(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}

struct HapgoodRoute {
  Eigen::Matrix3d precession;  // GEI J2000 -> GEI mean of date
  Eigen::Matrix3d modToGse;    // GEI mean of date -> GSE
  double sunLongitudeRad;      // lambda_sun
  double obliquityRad;         // epsilon
};

// tJdTt: the Julian date (TT) of the epoch. Hapgood's argument is UT; TT is given here so that
// the comparison measures the formulas, not the 64-69 s of TT - UT (0.0008 deg of Sun motion).
HapgoodRoute hapgood(double tJdTt) {
  const double mjd = tJdTt - 2400000.5;
  const double mjd0 = std::floor(mjd);
  const double t0 = (mjd0 - 51544.5) / 36525.0;  // Julian centuries from J2000 at 0 h
  const double h = (mjd - mjd0) * 24.0;          // hours of the day
  // Hapgood 1992, Sect. 2 (from the Astronomical Almanac low-precision Sun).
  const double m = (357.528 + 35999.050 * t0 + 0.04107 * h) * kDeg;
  const double lambda0 = (280.460 + 36000.772 * t0 + 0.04107 * h) * kDeg;
  const double lambda =
      lambda0 + ((1.915 - 0.0048 * t0) * std::sin(m) + 0.020 * std::sin(2 * m)) * kDeg;
  const double eps = (23.439 - 0.013 * t0) * kDeg;
  // Hapgood 1995 (Ann. Geophys. 13, 713): precession J2000 -> date with the IAU 1976 angles
  // (Lieske et al. 1977), T in Julian centuries of TT from J2000.
  const double t = (tJdTt - 2451545.0) / 36525.0;
  const double zeta = (2306.2181 * t + 0.30188 * t * t + 0.017998 * t * t * t) * kArcsec;
  const double z = (2306.2181 * t + 1.09468 * t * t + 0.018203 * t * t * t) * kArcsec;
  const double theta = (2004.3109 * t - 0.42665 * t * t - 0.041833 * t * t * t) * kArcsec;
  HapgoodRoute r;
  r.precession = axesAboutZ(-z) * axesAboutY(theta) * axesAboutZ(-zeta);
  r.modToGse = axesAboutZ(lambda) * axesAboutX(eps);
  r.sunLongitudeRad = std::remainder(lambda, 2 * kPi);
  r.obliquityRad = eps;
  return r;
}

// Angle of the rotation a * b^T (how far apart two rotations are), radians.
double angleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = 0.5 * ((a * b.transpose()).trace() - 1.0);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

core::Tt2000Ns utc(const char* text) {
  const auto t = core::parseUtcIso(text);
  EXPECT_TRUE(t.has_value()) << text;
  return t.value_or(0);
}

double jdTt(core::Tt2000Ns t) {
  const core::JulianDateTt jd = core::tt2000ToJulianDateTt(t);
  return jd.jd1 + jd.jd2;
}

// Eight epochs from 2000 to 2030: solstices, equinoxes, perihelion, aphelion and leap-second days.
constexpr const char* kEpochs[] = {
    "2000-01-01T12:00:00Z", "2003-03-21T00:00:00Z", "2007-07-04T06:30:00Z", "2012-06-30T23:59:59Z",
    "2016-12-21T10:44:00Z", "2020-09-22T13:31:00Z", "2025-01-04T13:28:00Z", "2030-12-31T18:00:00Z",
};

// The accuracy the issue asks for; the Almanac low-precision Sun that Hapgood uses is itself
// quoted at 0.01 deg (1950-2050), so this bounds the independent route's error as much as ours.
constexpr double kRouteAgreementRad = 0.01 * kDeg;

TEST(GeiToGse, AgreesWithHapgoodRouteAtEightEpochs) {
  double worst = 0.0;
  for (const char* text : kEpochs) {
    const core::Tt2000Ns t = utc(text);
    const GeiToGse erfa(t);
    const HapgoodRoute hap = hapgood(jdTt(t));
    const double total = angleBetween(erfa.geiJ2000ToGse().matrix(), hap.modToGse * hap.precession);
    const double precession = angleBetween(erfa.precession().matrix(), hap.precession);
    const double dLambda = std::remainder(erfa.sunLongitudeRad() - hap.sunLongitudeRad, 2 * kPi);
    const double dEps = erfa.obliquityRad() - hap.obliquityRad;
    std::printf(
        "  %s  GEI_J2000->GSE %.5f deg  (precession %.2e deg, sun longitude %+.5f deg, "
        "obliquity %+.5f deg)\n",
        text, total / kDeg, precession / kDeg, dLambda / kDeg, dEps / kDeg);
    RecordProperty(std::string("angle_deg_") + text, std::to_string(total / kDeg));
    EXPECT_LT(total, kRouteAgreementRad) << text;
    // IAU 2006 and IAU 1976 precession differ by well under an arcsecond over 30 years.
    EXPECT_LT(precession, 1.0 * kArcsec) << text;
    worst = std::max(worst, total);
  }
  std::printf("  worst %.5f deg\n", worst / kDeg);
}

TEST(GeiToGse, MatricesAreProperRotations) {
  for (const char* text : kEpochs) {
    const GeiToGse g(utc(text));
    EXPECT_TRUE(g.precession().isProperRotation(8 * kEps)) << text;
    EXPECT_TRUE(g.modToGse().isProperRotation(8 * kEps)) << text;
    EXPECT_TRUE(g.geiJ2000ToGse().isProperRotation(16 * kEps)) << text;
  }
}

TEST(GeiToGse, AxesAreTheSunAndTheEclipticPole) {
  for (const char* text : kEpochs) {
    const GeiToGse g(utc(text));
    const core::Vec3<core::frame::Gse> sun = g.modToGse() * g.sunDirection();
    // X towards the apparent Sun, up to its ecliptic latitude (removed by the projection).
    EXPECT_NEAR(sun.y(), 0.0, 4 * kEps) << text;
    EXPECT_NEAR(sun.z(), std::sin(g.sunLatitudeRad()), 4 * kEps) << text;
    EXPECT_LT(std::abs(g.sunLatitudeRad()), 1.5 * kArcsec) << text;
    // Z is the ecliptic pole of date: perpendicular to the mean-of-date equinox (GEI X) and at
    // the obliquity from the mean-of-date equator pole (GEI Z).
    const Eigen::Vector3d pole = g.modToGse().matrix().row(2);
    EXPECT_NEAR(pole.x(), 0.0, 4 * kEps);
    EXPECT_NEAR(std::acos(pole.z()), g.obliquityRad(), 16 * kEps);
  }
}

TEST(GeiToGse, XIncludesTheAnnualAberrationOfTheSun) {
  // Only the aberration is isolated here, so ERFA's own ephemeris gives the geometric Sun: the
  // apparent Sun lags the geometric one by kappa = 20.4955 arcsec times (1 +- 0.0175) along the
  // ecliptic (its longitude is smaller): the orbital speed varies by the eccentricity 0.0167, and
  // the Earth's 12.6 m/s about the Earth-Moon barycentre adds 4e-4 of the 29.8 km/s.
  for (const char* text : kEpochs) {
    const core::Tt2000Ns t = utc(text);
    const core::JulianDateTt jd = core::tt2000ToJulianDateTt(t);
    double pvh[2][3], pvb[2][3], rb[3][3], rp[3][3], rbp[3][3];
    eraEpv00(jd.jd1, jd.jd2, pvh, pvb);
    eraBp06(jd.jd1, jd.jd2, rb, rp, rbp);
    Eigen::Matrix3d icrsToMod;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) icrsToMod(i, j) = rbp[i][j];
    const Eigen::Vector3d geometric =
        -(icrsToMod * Eigen::Vector3d(pvh[0][0], pvh[0][1], pvh[0][2])).normalized();
    const GeiToGse g(t);
    const Eigen::Vector3d apparent = g.sunDirection().v;
    const double angle = std::acos(std::clamp(geometric.dot(apparent), -1.0, 1.0));
    EXPECT_GT(angle, 20.4955 * (1 - 0.0175) * kArcsec) << text;
    EXPECT_LT(angle, 20.4955 * (1 + 0.0175) * kArcsec) << text;
    const double geometricLongitude = std::atan2(g.modToGse().matrix().row(1).dot(geometric),
                                                 g.modToGse().matrix().row(0).dot(geometric));
    EXPECT_GT(geometricLongitude, 0.0) << text;  // the Sun (GSE X) lags the geometric direction
  }
}

TEST(GeiToGse, AtJ2000TheEclipticPoleIsAtRa270Dec66p56) {
  // At J2000.0 the mean of date is J2000 itself: the north ecliptic pole is at RA 270 deg,
  // Dec 90 deg - 23.4392794 deg (IAU 2006 eps0 = 84381.406 arcsec).
  const GeiToGse g(0);
  EXPECT_LE((g.precession().matrix() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
            8 * kEps);
  const double eps0 = 84381.406 * kArcsec;
  EXPECT_NEAR(g.obliquityRad(), eps0, 4 * kEps);
  const auto pole = g.geiJ2000ToGse() * unitVectorFromRaDec(270.0, 90.0 - eps0 / kDeg);
  EXPECT_NEAR(pole.z(), 1.0, 8 * kEps);
}

TEST(GeiToGse, SunLongitudeAdvancesAboutADegreePerDay) {
  // Near perihelion (early January) the Sun moves 1.019 deg/day, near aphelion 0.953 deg/day.
  const core::Tt2000Ns day = 86400 * core::kNsPerSecond;
  const core::Tt2000Ns perihelion = utc("2025-01-04T13:28:00Z");
  const core::Tt2000Ns aphelion = utc("2025-07-03T19:55:00Z");
  auto rate = [day](core::Tt2000Ns t) {
    return std::remainder(
               GeiToGse(t + day / 2).sunLongitudeRad() - GeiToGse(t - day / 2).sunLongitudeRad(),
               2 * kPi) /
           kDeg;
  };
  EXPECT_NEAR(rate(perihelion), 1.0194, 0.0005);
  EXPECT_NEAR(rate(aphelion), 0.9532, 0.0005);
}

}  // namespace
}  // namespace staff::frames
