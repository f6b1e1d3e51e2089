// GeiToGse: GEI J2000 -> mean equator and equinox of date -> GSE at one time, from ERFA.
#pragma once

#include "core/Time.hpp"
#include "core/Vec3.hpp"

namespace staff::frames {

// The rotations from GEI J2000 to GSE at time t (ICD 9, paper 5.7), with their ingredients:
//   GEI J2000 -> GEI mean of date: IAU 2006 precession (eraBp06, the rp matrix: J2000 mean
//     equator/equinox to mean of date; no nutation, see docs/frames.md for why none is needed);
//   GEI mean of date -> GSE: Z the pole of the mean ecliptic of date (IAU 2006 mean obliquity,
//     eraObl06), X the apparent geocentric Sun direction (Earth heliocentric position and velocity
//     from eraEpv00, annual aberration by eraAb) projected onto the ecliptic, Y = Z x X.
// Time: TT from TT2000; ERFA's TDB arguments are given TT (|TDB - TT| < 2 ms moves the Sun by
// less than 3e-8 deg). eraEpv00 is valid 1900-2100. Immutable value; about 25 us to build, so
// streams go through GeiToGseInterpolator.
class GeiToGse {
 public:
  explicit GeiToGse(core::Tt2000Ns t);

  using Precession = core::Transform<core::frame::GeiMod, core::frame::GeiJ2000>;
  using ModToGse = core::Transform<core::frame::Gse, core::frame::GeiMod>;
  using J2000ToGse = core::Transform<core::frame::Gse, core::frame::GeiJ2000>;

  core::Tt2000Ns time() const { return t_; }
  const Precession& precession() const { return precession_; }
  const ModToGse& modToGse() const { return modToGse_; }
  // modToGse() * precession(): the matrix `staff frames gei2gse` prints.
  const J2000ToGse& geiJ2000ToGse() const { return j2000ToGse_; }

  // Apparent direction of the Sun from the Earth's centre (unit), mean equator/equinox of date.
  const core::Vec3<core::frame::GeiMod>& sunDirection() const { return sunMod_; }
  // Mean obliquity of the ecliptic of date (IAU 2006), radians.
  double obliquityRad() const { return obliquityRad_; }
  // Ecliptic longitude and latitude of the apparent Sun, mean ecliptic and equinox of date, rad.
  // The latitude (below 1.5 arcsec) is what the projection onto the ecliptic removes from X.
  double sunLongitudeRad() const { return sunLongitudeRad_; }
  double sunLatitudeRad() const { return sunLatitudeRad_; }

 private:
  core::Tt2000Ns t_ = 0;                    // the epoch
  Precession precession_;                   // GEI J2000 -> GEI mean of date
  ModToGse modToGse_;                       // GEI mean of date -> GSE
  J2000ToGse j2000ToGse_;                   // the product
  core::Vec3<core::frame::GeiMod> sunMod_;  // apparent Sun direction, mean of date
  double obliquityRad_ = 0.0;               // mean obliquity of date
  double sunLongitudeRad_ = 0.0;            // apparent Sun, in [0, 2 pi)
  double sunLatitudeRad_ = 0.0;             // apparent Sun
};

}  // namespace staff::frames
