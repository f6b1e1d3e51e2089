// AttitudeHistory: sorted, bounded store of spin-axis attitudes and their GSE view.
#include "frames/AttitudeHistory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/Error.hpp"
#include "frames/Sr2ToGse.hpp"

namespace staff::frames {

void AttitudeHistoryConfig::validate() const {
  if (maxEntries < 1)
    throw core::ConfigError("frames.attitude.max_entries", "must be at least 1",
                            "give how many attitudes to keep, e.g. 1024");
  if (!std::isfinite(gseNodeSpacingS) || gseNodeSpacingS < 0.0 || gseNodeSpacingS > 3600.0)
    throw core::ConfigError("frames.attitude.gse_node_spacing_s", "must be within 0..3600",
                            "give the GEI -> GSE node spacing in seconds, e.g. 60 (0: exact)");
}

core::Vec3<core::frame::GeiJ2000> unitVectorFromRaDec(double raDeg, double decDeg) {
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  const double ra = raDeg * kDegToRad, dec = decDeg * kDegToRad;
  return core::Vec3<core::frame::GeiJ2000>(std::cos(dec) * std::cos(ra),
                                           std::cos(dec) * std::sin(ra), std::sin(dec));
}

namespace {

// Validates before the interpolator is built from the spacing.
core::Tt2000Ns validatedSpacingNs(const AttitudeHistoryConfig& config) {
  config.validate();
  return std::llround(config.gseNodeSpacingS * 1e9);
}

}  // namespace

AttitudeHistory::AttitudeHistory(const AttitudeHistoryConfig& config)
    : config_(config), gse_(validatedSpacingNs(config)) {}

void AttitudeHistory::reset() {
  entries_.clear();
  invalid_ = 0;
}

AttitudeVerdict AttitudeHistory::add(core::Tt2000Ns validFrom, double raDeg, double decDeg) {
  if (!std::isfinite(raDeg) || !std::isfinite(decDeg) || std::abs(decDeg) > 90.0) {
    ++invalid_;
    return AttitudeVerdict::kInvalid;
  }
  const Entry e{validFrom, unitVectorFromRaDec(raDeg, decDeg)};
  auto it = std::lower_bound(entries_.begin(), entries_.end(), validFrom,
                             [](const Entry& x, core::Tt2000Ns v) { return x.validFrom < v; });
  if (it != entries_.end() && it->validFrom == validFrom) {
    *it = e;
  } else {
    entries_.insert(it, e);
  }
  if (entries_.size() > config_.maxEntries) {
    entries_.pop_front();
  }
  return AttitudeVerdict::kAccepted;
}

std::optional<core::Vec3<core::frame::GeiJ2000>> AttitudeHistory::spinAxisGeiJ2000(
    core::Tt2000Ns t) const {
  // The last entry valid from t or earlier.
  auto it = std::upper_bound(entries_.begin(), entries_.end(), t,
                             [](core::Tt2000Ns v, const Entry& x) { return v < x.validFrom; });
  if (it == entries_.begin()) return std::nullopt;
  return std::prev(it)->axis;
}

std::optional<core::Vec3<core::frame::GeiJ2000>> AttitudeHistory::spinAxisGeiJ2000(
    core::Tt2000Ns t, core::Tt2000Ns& until) const {
  auto it = std::upper_bound(entries_.begin(), entries_.end(), t,
                             [](core::Tt2000Ns v, const Entry& x) { return v < x.validFrom; });
  until = it == entries_.end() ? std::numeric_limits<core::Tt2000Ns>::max() : it->validFrom;
  if (it == entries_.begin()) return std::nullopt;
  return std::prev(it)->axis;
}

std::optional<core::Vec3<core::frame::Gse>> AttitudeHistory::spinAxisGse(core::Tt2000Ns t) const {
  const auto axis = spinAxisGeiJ2000(t);
  if (!axis) return std::nullopt;
  return gse_.at(t) * *axis;
}

std::optional<core::Transform<core::frame::Gse, core::frame::Sr2>> AttitudeHistory::sr2ToGse(
    core::Tt2000Ns t) const {
  return sr2ToGse(t, spinAxisGeiJ2000(t));
}

std::optional<core::Transform<core::frame::Gse, core::frame::Sr2>> AttitudeHistory::sr2ToGse(
    core::Tt2000Ns t, const std::optional<core::Vec3<core::frame::GeiJ2000>>& axisGeiJ2000) const {
  if (!axisGeiJ2000) return std::nullopt;
  return frames::sr2ToGse(gse_.at(t) * *axisGeiJ2000);
}

}  // namespace staff::frames
