// AttitudeHistory: the spin axis from attitude packets (ICD 6), piecewise constant in time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

#include "core/Time.hpp"
#include "core/Vec3.hpp"
#include "frames/GeiToGseInterpolator.hpp"

namespace staff::frames {

struct AttitudeHistoryConfig {
  std::size_t maxEntries = 1024;  // attitudes kept; the oldest are dropped first
  double gseNodeSpacingS = 60.0;  // GEI -> GSE exact every this often, interpolated between
                                  // (GeiToGseInterpolator; 0 = exact at every query), <= 3600

  // Throws core::ConfigError naming the field ("frames.attitude.max_entries", ...).
  void validate() const;
};

enum class AttitudeVerdict : std::uint8_t {
  kAccepted,  // stored (replacing one with the same valid-from time, if any)
  kInvalid,   // RA or Dec not finite, or |Dec| > 90 deg: dropped and counted
};

// Unit vector of right ascension and declination (degrees) in GEI J2000.
core::Vec3<core::frame::GeiJ2000> unitVectorFromRaDec(double raDeg, double decDeg);

// Stores the spin-axis attitudes (RA/Dec, GEI J2000) by valid-from time, at most maxEntries
// (memory constant); each holds from its valid-from time until the next one. Before the first
// attitude, or before the oldest one still held once older ones were dropped, nothing is known:
// the queries return nullopt and the caller flags kAttitudeMissing. Attitudes may arrive in any
// order. No delay of its own. Not thread-safe (the GSE queries update a cache of GEI -> GSE
// nodes): one instance per spacecraft.
class AttitudeHistory {
 public:
  explicit AttitudeHistory(const AttitudeHistoryConfig& config = {});

  AttitudeVerdict add(core::Tt2000Ns validFrom, double raDeg, double decDeg);

  // The spin axis in force at t, GEI J2000; nullopt when none is known.
  std::optional<core::Vec3<core::frame::GeiJ2000>> spinAxisGeiJ2000(core::Tt2000Ns t) const;
  // The same, and the time until which it stays in force (the next attitude's valid-from time, or
  // the largest time): for runs of samples in time order, one look-up per attitude.
  std::optional<core::Vec3<core::frame::GeiJ2000>> spinAxisGeiJ2000(core::Tt2000Ns t,
                                                                    core::Tt2000Ns& until) const;
  // The same in GSE of date t (GeiToGse, through GeiToGseInterpolator).
  std::optional<core::Vec3<core::frame::Gse>> spinAxisGse(core::Tt2000Ns t) const;
  // SR2 -> GSE at t (ICD 9, Sr2ToGse); nullopt when the attitude is not known, or when the spin
  // axis lies within kMinSpinSunSine of the Earth-Sun line.
  std::optional<core::Transform<core::frame::Gse, core::frame::Sr2>> sr2ToGse(
      core::Tt2000Ns t) const;
  // The same for a spin axis looked up earlier (spinAxisGeiJ2000 at t): the pipeline fixes the
  // axis of a sample before it is output, so that attitudes arriving in between do not change it.
  std::optional<core::Transform<core::frame::Gse, core::frame::Sr2>> sr2ToGse(
      core::Tt2000Ns t, const std::optional<core::Vec3<core::frame::GeiJ2000>>& axisGeiJ2000) const;

  void reset();
  std::size_t size() const { return entries_.size(); }
  // GEI -> GSE node spacing (0: exact at every query).
  core::Tt2000Ns gseNodeSpacingNs() const { return gse_.nodeSpacingNs(); }
  std::uint64_t invalidCount() const { return invalid_; }

 private:
  struct Entry {
    core::Tt2000Ns validFrom = 0;
    core::Vec3<core::frame::GeiJ2000> axis;  // unit spin axis
  };

  AttitudeHistoryConfig config_;      // validated settings
  std::deque<Entry> entries_;         // by validFrom, strictly increasing; at most maxEntries
  mutable GeiToGseInterpolator gse_;  // GEI J2000 -> GSE, two cached nodes
  std::uint64_t invalid_ = 0;         // kInvalid verdicts
};

}  // namespace staff::frames
