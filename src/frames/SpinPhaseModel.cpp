// SpinPhaseModel: sun-pulse judging, segment bookkeeping and phase evaluation (ICD 9, paper 5.6).
#include "frames/SpinPhaseModel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/Error.hpp"

namespace staff::frames {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kNsToS = 1e-9;

bool positiveFinite(double v) {
  return std::isfinite(v) && v > 0.0;
}

core::Tt2000Ns secondsToNs(double s) {
  return static_cast<core::Tt2000Ns>(std::llround(s * 1e9));
}

// phi0 + 2 pi * turns, wrapped to [0, 2 pi). Only the fractional part of `turns` matters, and it
// is taken before scaling so that many whole spins cost no precision.
double phaseFromTurns(double phi0Rad, double turns) {
  const double frac = turns - std::floor(turns);
  const double x = phi0Rad + kTwoPi * frac;
  // fmod by subtraction where that is exact (x in [2 pi, 4 pi): Sterbenz), the same bits as fmod
  // at a fraction of its cost (it is evaluated per sample).
  double phi = x >= 0.0 && x < kTwoPi            ? x
               : x >= kTwoPi && x < 2.0 * kTwoPi ? x - kTwoPi
                                                 : std::fmod(x, kTwoPi);
  if (phi < 0.0) phi += kTwoPi;
  if (phi >= kTwoPi) phi = 0.0;  // a tiny negative remainder plus 2 pi can round to 2 pi
  return phi;
}

SpinPhase noModel() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return SpinPhase{nan, nan, core::kNoSpinModel};
}

}  // namespace

void SpinPhaseModelConfig::validate() const {
  const std::string p = "frames.spin_phase.";
  if (!positiveFinite(minPeriodS) || !positiveFinite(maxPeriodS) || minPeriodS >= maxPeriodS)
    throw core::ConfigError(p + "min_period_s", "must be positive and below max_period_s",
                            "give the range of plausible reported spin periods, e.g. 0.5 and 60");
  if (!positiveFinite(pulseToleranceRad) || pulseToleranceRad >= kTwoPi / 4.0)
    throw core::ConfigError(p + "pulse_tolerance_rad",
                            "must be positive and below a quarter spin (pi/2; so that the whole "
                            "number of spins in a gap is unambiguous)",
                            "give the sun-pulse disagreement allowance, e.g. 0.1 deg = 0.001745");
  if (!std::isfinite(periodUncertaintyS) || periodUncertaintyS < 0.0)
    throw core::ConfigError(p + "period_uncertainty_s", "must be finite and >= 0",
                            "give the per-spin uncertainty of the reported period, e.g. 1e-6");
  if (!std::isfinite(maxBridgeS) || maxBridgeS < maxPeriodS)
    throw core::ConfigError(p + "max_bridge_s", "must be finite and at least max_period_s",
                            "give the longest pulse gap to bridge, e.g. 600");
  if (!std::isfinite(maxExtrapolationS) || maxExtrapolationS < 0.0)
    throw core::ConfigError(p + "max_extrapolation_s", "must be finite and >= 0",
                            "give how far to extrapolate past the pulses, e.g. 60");
  if (!std::isfinite(suspectWindowTurns) || suspectWindowTurns < 0.0)
    throw core::ConfigError(p + "suspect_window_turns", "must be finite and >= 0",
                            "give the half-width of the suspect window in spins, e.g. 1");
  if (reanchorAfterPulses < 2)
    throw core::ConfigError(p + "reanchor_after_pulses", "must be at least 2",
                            "give how many agreeing flagged pulses restart the model, e.g. 3");
  if (maxPulses < 2)
    throw core::ConfigError(p + "max_pulses", "must be at least 2",
                            "give the accepted-pulse history length, e.g. 4096");
  if (maxFlaggedPulses < 1)
    throw core::ConfigError(p + "max_flagged_pulses", "must be at least 1",
                            "give the flagged-pulse history length, e.g. 256");
}

SpinPhaseModel::SpinPhaseModel(const SpinPhaseModelConfig& config, double phi0Rad)
    : config_(config), phi0Rad_(phi0Rad) {
  config_.validate();
  maxExtrapolationNs_ = secondsToNs(config_.maxExtrapolationS);
  if (!std::isfinite(phi0Rad))
    throw core::ConfigError("frames.phi0_rad", "is not finite",
                            "give the azimuth of SRS X at the sun pulse in radians (default 0)");
  candidates_.reserve(static_cast<std::size_t>(config_.reanchorAfterPulses));
}

void SpinPhaseModel::reset() {
  forgetPulses();
  lastResidualS_ = 0.0;
  counts_ = PulseCounts{};
}

void SpinPhaseModel::forgetPulses() {
  pulses_.clear();
  flagged_.clear();
  candidates_.clear();
  behind_.clear();
  maxHalfWidthNs_ = 0;
  pruned_ = false;
}

SpinPhaseModel::Fit SpinPhaseModel::judge(const Pulse& a, core::Tt2000Ns tb, double periodB) const {
  // Judged with the reported periods, not the measured ones: a genuine period change shows in
  // the reported periods and is accepted, while a bad pulse time does not fit round(g/T) spins.
  // The spin may have changed anywhere in the gap (a ramp, or a step as in a manoeuvre), so n
  // spins last between n * min(T_a, T_b) and n * max(T_a, T_b).
  const double gapS = static_cast<double>(tb - a.t) * kNsToS;
  const double lo = std::min(a.reportedPeriodS, periodB), hi = std::max(a.reportedPeriodS, periodB);
  Fit fit;
  fit.turns = std::llround(gapS / (0.5 * (lo + hi)));
  const double n = static_cast<double>(fit.turns);
  fit.residualS = gapS - std::clamp(gapS, n * lo, n * hi);
  const double tolS =
      config_.pulseToleranceRad / kTwoPi * (0.5 * (lo + hi)) + n * config_.periodUncertaintyS;
  fit.ok = fit.turns >= 1 && std::abs(fit.residualS) <= tolS;
  return fit;
}

void SpinPhaseModel::push(const Pulse& p) {
  pulses_.push_back(p);
  if (pulses_.size() > config_.maxPulses) {
    pulses_.pop_front();
    pruned_ = true;
  }
}

void SpinPhaseModel::startSegment(const std::vector<Pulse>& run) {
  for (std::size_t i = 0; i < run.size(); ++i) {
    Pulse p = run[i];
    if (i == 0) p.turns = 0;
    push(p);
  }
  candidates_.clear();  // after the loop: `run` may be candidates_ itself
  ++counts_.newSegments;
}

void SpinPhaseModel::flag(core::Tt2000Ns t) {
  // The window is sized with the period the model has now (the flagged pulse's own reported
  // period is not trusted).
  const double periodS = periodEndingAt(pulses_.size() - 1);
  const FlagWindow w{t, secondsToNs(config_.suspectWindowTurns * periodS)};
  // In time order (a flagged pulse may lie before an earlier flagged one: only accepted pulses
  // order the stream).
  const auto at =
      std::upper_bound(flagged_.begin(), flagged_.end(), t,
                       [](core::Tt2000Ns v, const FlagWindow& f) { return v < f.center; });
  flagged_.insert(at, w);
  maxHalfWidthNs_ = std::max(maxHalfWidthNs_, w.halfWidthNs);
  if (flagged_.size() > config_.maxFlaggedPulses) flagged_.pop_front();
}

PulseVerdict SpinPhaseModel::addPulse(core::Tt2000Ns t, double reportedPeriodS) {
  if (!std::isfinite(reportedPeriodS) || reportedPeriodS < config_.minPeriodS ||
      reportedPeriodS > config_.maxPeriodS) {
    ++counts_.invalid;
    return PulseVerdict::kInvalid;
  }
  const Pulse p{t, reportedPeriodS, 0};
  if (!pulses_.empty() && t <= pulses_.back().t) return addBehind(p);
  behind_.clear();
  if (pulses_.empty()) {
    push(p);
    ++counts_.accepted;
    return PulseVerdict::kAccepted;
  }
  const Pulse& last = pulses_.back();
  if (static_cast<double>(t - last.t) * kNsToS > config_.maxBridgeS) {
    startSegment({p});
    return PulseVerdict::kNewSegment;
  }
  const Fit fit = judge(last, t, reportedPeriodS);
  lastResidualS_ = fit.residualS;
  if (fit.ok) {
    push(Pulse{t, reportedPeriodS, fit.turns});
    candidates_.clear();
    ++counts_.accepted;
    return PulseVerdict::kAccepted;
  }
  // A run of flagged pulses that agree with each other means the model is what went wrong (an
  // on-board time jump, say): after reanchorAfterPulses of them, they start a new segment. The
  // earlier ones of the run stay counted as flagged and keep their suspect windows.
  Pulse candidate = p;
  if (!candidates_.empty()) {
    const Fit chain = judge(candidates_.back(), t, reportedPeriodS);
    if (chain.ok) {
      candidate.turns = chain.turns;
    } else {
      candidates_.clear();
    }
  }
  candidates_.push_back(candidate);
  if (candidates_.size() >= static_cast<std::size_t>(config_.reanchorAfterPulses)) {
    startSegment(candidates_);
    return PulseVerdict::kNewSegment;
  }
  flag(t);
  ++counts_.flagged;
  return PulseVerdict::kFlagged;
}

PulseVerdict SpinPhaseModel::addBehind(const Pulse& p) {
  // Not later than the last accepted pulse. A repeat of a pulse time is dropped. Otherwise either
  // a stray pulse (dropped), or the pulses after the last accepted one were wrong: a pulse far
  // ahead took the model there (a corrupt or forged time), or the on-board clock went back. Then
  // the pulses keep coming behind it, agreeing with each other: reanchorAfterPulses of them
  // replace every pulse and suspect window from their first one on, as a new segment.
  const auto same = std::lower_bound(pulses_.begin(), pulses_.end(), p.t,
                                     [](const Pulse& a, core::Tt2000Ns v) { return a.t < v; });
  const bool repeat = same != pulses_.end() && same->t == p.t;
  if (!repeat) {
    Pulse q = p;
    if (!behind_.empty()) {
      const Fit chain = judge(behind_.back(), p.t, p.reportedPeriodS);
      if (p.t > behind_.back().t && chain.ok)
        q.turns = chain.turns;
      else
        behind_.clear();
    }
    behind_.push_back(q);
    if (behind_.size() >= static_cast<std::size_t>(config_.reanchorAfterPulses)) {
      const core::Tt2000Ns from = behind_.front().t;
      while (!pulses_.empty() && pulses_.back().t >= from) pulses_.pop_back();
      while (!flagged_.empty() && flagged_.back().center >= from) flagged_.pop_back();
      startSegment(behind_);
      behind_.clear();
      return PulseVerdict::kNewSegment;
    }
  }
  ++counts_.outOfOrder;
  return PulseVerdict::kOutOfOrder;
}

double SpinPhaseModel::periodEndingAt(std::size_t i) const {
  const Pulse& p = pulses_[i];
  if (i == 0 || p.turns == 0) return p.reportedPeriodS;
  return static_cast<double>(p.t - pulses_[i - 1].t) * kNsToS / static_cast<double>(p.turns);
}

double SpinPhaseModel::periodStartingAt(std::size_t i) const {
  if (i + 1 >= pulses_.size() || pulses_[i + 1].turns == 0) return pulses_[i].reportedPeriodS;
  return periodEndingAt(i + 1);
}

bool SpinPhaseModel::suspect(core::Tt2000Ns t) const {
  // Centres are in time order; only windows with centre within the widest half-width can hold t.
  auto it = std::lower_bound(flagged_.begin(), flagged_.end(), t - maxHalfWidthNs_,
                             [](const FlagWindow& w, core::Tt2000Ns v) { return w.center < v; });
  for (; it != flagged_.end() && it->center <= t + maxHalfWidthNs_; ++it) {
    if (t >= it->center - it->halfWidthNs && t <= it->center + it->halfWidthNs) return true;
  }
  return false;
}

template <class SecondsFrom>
SpinPhase SpinPhaseModel::evaluateAt(core::Tt2000Ns t, const SecondsFrom& secondsFrom) const {
  if (pulses_.empty()) return noModel();
  // First pulse later than t: the interval [before, after) holds t. Samples come in time order, so
  // the interval of the last call (or the next one) usually holds t: checked, then searched.
  const std::size_t n = pulses_.size();
  auto holds = [&](std::size_t i) {
    return i <= n && (i == 0 || pulses_[i - 1].t <= t) && (i == n || t < pulses_[i].t);
  };
  std::size_t i = hint_;
  if (!holds(i) && !holds(++i))
    i = static_cast<std::size_t>(
        std::upper_bound(pulses_.begin(), pulses_.end(), t,
                         [](core::Tt2000Ns v, const Pulse& p) { return v < p.t; }) -
        pulses_.begin());
  hint_ = i;
  const auto after = pulses_.begin() + static_cast<std::ptrdiff_t>(i);
  const bool hasBefore = after != pulses_.begin();
  const bool hasAfter = after != pulses_.end();
  SpinPhase out;
  if (hasBefore && hasAfter && after->turns > 0) {
    // Inside a bridged interval: exactly 2 pi * turns from one pulse to the next (ICD 9).
    const Pulse& a = *(after - 1);
    const double intervalS = static_cast<double>(after->t - a.t) * kNsToS;
    out.phiRad =
        phaseFromTurns(phi0Rad_, secondsFrom(a.t) / intervalS * static_cast<double>(after->turns));
    out.periodS = intervalS / static_cast<double>(after->turns);
  } else {
    // Before the first pulse, after the last, or between segments: extrapolate from the nearest
    // pulse with the measured period of the interval next to it.
    if (!hasBefore && pruned_) return noModel();  // that history is no longer held
    const std::size_t iAfter = static_cast<std::size_t>(after - pulses_.begin());
    const double dtBefore = hasBefore ? secondsFrom((after - 1)->t) : 0.0;
    const double dtAfter = hasAfter ? secondsFrom(after->t) : 0.0;  // <= 0
    const bool useBefore = hasBefore && (!hasAfter || dtBefore <= -dtAfter);
    const double dt = useBefore ? dtBefore : dtAfter;
    const core::Tt2000Ns ref = useBefore ? (after - 1)->t : after->t;
    if (std::abs(t - ref) > maxExtrapolationNs_) return noModel();
    out.periodS = useBefore ? periodEndingAt(iAfter - 1) : periodStartingAt(iAfter);
    out.phiRad = phaseFromTurns(phi0Rad_, dt / out.periodS);
    out.flags |= core::kSpinPhaseExtrapolated;
  }
  if (suspect(t)) out.flags |= core::kSpinPhaseSuspect;
  return out;
}

SpinPhase SpinPhaseModel::evaluate(core::Tt2000Ns t) const {
  return evaluateAt(t, [t](core::Tt2000Ns ref) { return static_cast<double>(t - ref) * kNsToS; });
}

SpinPhase SpinPhaseModel::evaluate(const core::SampleClock& clock, std::int64_t k) const {
  return evaluateAt(clock.timeNs(k),
                    [&clock, k](core::Tt2000Ns ref) { return clock.secondsFrom(ref, k); });
}

void SpinPhaseModel::evaluate(const core::SampleClock& clock, std::int64_t k0,
                              std::span<SpinPhase> out) const {
  core::SampleCursor cur(clock, k0);
  const auto secondsFrom = [&cur](core::Tt2000Ns ref) { return cur.secondsFrom(ref); };
  std::size_t j = 0;
  while (j < out.size()) {
    // One sample the general way (it finds the interval and leaves it in hint_) ...
    out[j++] = evaluateAt(cur.timeNs(), secondsFrom);
    cur.next();
    const std::size_t i = hint_;
    if (i > 0 && i == pulses_.size()) {
      // ... or the rest of the extrapolation after the last pulse (the newest samples of a live
      // or batch stream), with the same arithmetic as evaluateAt's extrapolation branch.
      const Pulse& last = pulses_[i - 1];
      const double periodS = periodEndingAt(i - 1);
      const auto firstWindow =
          std::lower_bound(flagged_.begin(), flagged_.end(), last.t - maxHalfWidthNs_,
                           [](const FlagWindow& w, core::Tt2000Ns v) { return w.center < v; });
      const bool mayBeSuspect = firstWindow != flagged_.end();
      for (; j < out.size(); ++j, cur.next()) {
        const core::Tt2000Ns t = cur.timeNs();
        if (std::abs(t - last.t) > maxExtrapolationNs_) {
          out[j] = noModel();
          continue;
        }
        SpinPhase& o = out[j];
        o.periodS = periodS;
        o.phiRad = phaseFromTurns(phi0Rad_, cur.secondsFrom(last.t) / periodS);
        o.flags = core::kSpinPhaseExtrapolated |
                  (mayBeSuspect && suspect(t) ? core::kSpinPhaseSuspect : core::QualityFlags{0});
      }
      continue;
    }
    if (i == 0 || i >= pulses_.size() || pulses_[i].turns == 0) continue;  // not bridged
    // ... then the rest of its bridged interval [a, b) with the same arithmetic as evaluateAt.
    const Pulse& a = pulses_[i - 1];
    const Pulse& b = pulses_[i];
    const double intervalS = static_cast<double>(b.t - a.t) * kNsToS;
    const double turnsPerInterval = static_cast<double>(b.turns);
    const double periodS = intervalS / turnsPerInterval;
    const auto firstWindow =
        std::lower_bound(flagged_.begin(), flagged_.end(), a.t - maxHalfWidthNs_,
                         [](const FlagWindow& w, core::Tt2000Ns v) { return w.center < v; });
    const bool mayBeSuspect =
        firstWindow != flagged_.end() && firstWindow->center <= b.t + maxHalfWidthNs_;
    for (; j < out.size(); ++j, cur.next()) {
      const core::Tt2000Ns t = cur.timeNs();
      if (t >= b.t) break;
      SpinPhase& o = out[j];
      o.phiRad = phaseFromTurns(phi0Rad_, cur.secondsFrom(a.t) / intervalS * turnsPerInterval);
      o.periodS = periodS;
      o.flags = mayBeSuspect && suspect(t) ? core::kSpinPhaseSuspect : core::QualityFlags{0};
    }
  }
}

}  // namespace staff::frames
