// GeiToGse: ERFA precession, obliquity, Earth ephemeris and aberration assembled into GSE axes.
#include "frames/GeiToGse.hpp"

#include <erfa.h>
#include <erfam.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace staff::frames {
namespace {

Eigen::Matrix3d fromErfa(const double m[3][3]) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = m[i][j];
  return out;
}

}  // namespace

GeiToGse::GeiToGse(core::Tt2000Ns t) : t_(t) {
  const core::JulianDateTt jd = core::tt2000ToJulianDateTt(t);

  // Precession: rb is the frame bias ICRS -> mean J2000, rp the precession mean J2000 -> mean of
  // date, rbp = rp * rb. GEI J2000 (the attitude packets' frame) is the mean J2000 frame: rp.
  // ERFA's ephemeris is in ICRS axes: rbp.
  double rb[3][3], rp[3][3], rbp[3][3];
  eraBp06(jd.jd1, jd.jd2, rb, rp, rbp);
  precession_ = Precession(fromErfa(rp));
  const Eigen::Matrix3d icrsToMod = fromErfa(rbp);

  // Apparent Sun. Earth heliocentric position p (au) and velocity v (au/day) in ICRS axes; the
  // geometric Earth-to-Sun direction is -p. Aberration with the heliocentric velocity v: the
  // Sun's barycentric motion enters both the light time and the barycentric aberration and
  // cancels to first order, leaving v (the classical 20.5 arcsec annual aberration of the Sun).
  double pvh[2][3], pvb[2][3];
  eraEpv00(jd.jd1, jd.jd2, pvh, pvb);  // status 1 (outside 1900-2100) only degrades accuracy
  const Eigen::Vector3d earthHelio(pvh[0][0], pvh[0][1], pvh[0][2]);
  const double distanceAu = earthHelio.norm();
  Eigen::Vector3d toSun = -earthHelio / distanceAu;
  double velocityC[3];
  for (int i = 0; i < 3; ++i) velocityC[i] = pvh[1][i] / ERFA_DC;
  const double v2 =
      velocityC[0] * velocityC[0] + velocityC[1] * velocityC[1] + velocityC[2] * velocityC[2];
  double natural[3] = {toSun.x(), toSun.y(), toSun.z()};
  double apparent[3];
  eraAb(natural, velocityC, distanceAu, std::sqrt(1.0 - v2), apparent);
  const Eigen::Vector3d sunMod =
      (icrsToMod * Eigen::Vector3d(apparent[0], apparent[1], apparent[2])).normalized();
  sunMod_ = core::Vec3<core::frame::GeiMod>(sunMod);

  // Mean ecliptic of date: its pole in the mean-of-date equatorial frame is R1(eps)^T * (0,0,1).
  obliquityRad_ = eraObl06(jd.jd1, jd.jd2);
  const double ce = std::cos(obliquityRad_), se = std::sin(obliquityRad_);
  const Eigen::Vector3d pole(0.0, -se, ce);
  // Sun in ecliptic coordinates (rotation about X by eps) for its longitude and latitude.
  const Eigen::Vector3d sunEcl(sunMod.x(), ce * sunMod.y() + se * sunMod.z(),
                               -se * sunMod.y() + ce * sunMod.z());
  sunLongitudeRad_ = std::atan2(sunEcl.y(), sunEcl.x());
  if (sunLongitudeRad_ < 0.0) sunLongitudeRad_ += 2.0 * std::numbers::pi;
  sunLatitudeRad_ = std::asin(std::clamp(sunEcl.z(), -1.0, 1.0));

  // GSE axes in mean-of-date coordinates: X the Sun projected onto the ecliptic, Z the pole.
  const Eigen::Vector3d x = (sunMod - sunMod.dot(pole) * pole).normalized();
  const Eigen::Vector3d y = pole.cross(x);
  Eigen::Matrix3d m;
  m.row(0) = x.transpose();
  m.row(1) = y.transpose();
  m.row(2) = pole.transpose();
  modToGse_ = ModToGse(m);
  j2000ToGse_ = modToGse_ * precession_;
}

}  // namespace staff::frames
