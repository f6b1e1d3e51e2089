// Sr2ToGse: the SR2 axes in GSE from the spin axis (ICD 9, paper 5.7).
#pragma once

#include <optional>

#include "core/Vec3.hpp"

namespace staff::frames {

// Smallest sine of the angle between the spin axis and the Earth-Sun line for which SR2 X is
// defined: closer than 1e-3 rad (0.06 deg), s x S is too short to give a direction (an error e
// in s turns SR2 X by e / sin), and the sun sensor that defines SR2 could not work either.
inline constexpr double kMinSpinSunSine = 1e-3;

// ICD 9: with s the unit spin axis in GSE and S = (1, 0, 0),
//   Z = s,  Y = (s x S) / |s x S|,  X = Y x Z,  B_GSE = [X Y Z] B_SR2.
// s need not be normalised. nullopt when s is zero or not finite, or within kMinSpinSunSine of
// the Earth-Sun line (the caller flags kAttitudeMissing: no GSE is invented).
std::optional<core::Transform<core::frame::Gse, core::frame::Sr2>> sr2ToGse(
    const core::Vec3<core::frame::Gse>& spinAxis);

}  // namespace staff::frames
