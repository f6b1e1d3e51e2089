// GeiToGseInterpolator: GEI J2000 -> GSE for many nearby times, from GeiToGse at spaced nodes.
#pragma once

#include <Eigen/Geometry>

#include "core/Time.hpp"
#include "core/Vec3.hpp"

namespace staff::frames {

// GeiToGse costs ~25 us (the Earth ephemeris); a 450 Hz stream asks for it every 2.2 ms, while
// the rotation turns by only ~2e-7 rad/s (the Sun's 1 deg/day). This evaluates GeiToGse exactly
// at nodes every nodeSpacing (on multiples of it since J2000, so results do not depend on the
// query order) and interpolates the rotation between the two nodes around t (normalised
// quaternion interpolation: the result is a rotation to rounding). Error: the departure of the
// true rotation from the geodesic between nodes, wdot * spacing^2 / 8 with wdot <= 1.6e-15 rad/s^2
// (orbital eccentricity and the Earth's monthly motion about the Earth-Moon barycentre): 7e-13 rad
// for 60 s nodes, measured against GeiToGse. nodeSpacingNs = 0 computes GeiToGse at every t.
//
// Stores the two nodes last used (no allocation). Not thread-safe: one per spacecraft.
class GeiToGseInterpolator {
 public:
  explicit GeiToGseInterpolator(core::Tt2000Ns nodeSpacingNs = 60 * core::kNsPerSecond);

  core::Transform<core::frame::Gse, core::frame::GeiJ2000> at(core::Tt2000Ns t);

  core::Tt2000Ns nodeSpacingNs() const { return spacingNs_; }

 private:
  core::Tt2000Ns spacingNs_ = 0;  // node spacing, >= 0
  bool haveNodes_ = false;        // q0_, q1_ hold the nodes at node0_ and node0_ + spacingNs_
  core::Tt2000Ns node0_ = 0;      // time of the first node in use
  Eigen::Quaterniond q0_, q1_;    // GEI J2000 -> GSE at the two nodes, same hemisphere
};

}  // namespace staff::frames
