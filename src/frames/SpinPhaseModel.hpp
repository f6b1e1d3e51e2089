// SpinPhaseModel: the ICD 9 spin phase phi(t) from sun pulses, built incrementally for streaming.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <numbers>
#include <optional>
#include <span>
#include <vector>

#include "core/QualityFlags.hpp"
#include "core/Time.hpp"

namespace staff::frames {

// How sun pulses are judged and how long history is kept (docs/frames.md, "Spin phase model").
struct SpinPhaseModelConfig {
  // A pulse b is accepted when its gap g from the last accepted pulse a fits n >= 1 whole spins,
  // n = round(g / T), T = (T_a + T_b) / 2, T_a and T_b the periods reported with them (ICD 5): g
  // lies in [n min(T_a, T_b), n max(T_a, T_b)] widened by
  // pulseToleranceRad / (2 pi) * T + n * periodUncertaintyS.

  // Allowance for the sun sensor's timing jitter: 0.1 deg of phase (1.1 ms at a 4 s spin).
  double pulseToleranceRad = std::numbers::pi / 1800.0;
  // Per-spin uncertainty of a reported period (ICD 5 resolution: 1 us).
  double periodUncertaintyS = 1e-6;
  // Reported periods outside [minPeriodS, maxPeriodS] are invalid input.
  double minPeriodS = 0.5;
  double maxPeriodS = 60.0;
  // A longer gap is not bridged: the next pulse starts a new segment.
  double maxBridgeS = 600.0;
  // Farther than this from every accepted pulse: kNoSpinModel.
  double maxExtrapolationS = 60.0;
  // Samples within this many spins of a flagged pulse get kSpinPhaseSuspect.
  double suspectWindowTurns = 1.0;
  // That many consecutive flagged pulses agreeing with each other start a new segment (the
  // model, not they, was wrong); so do that many agreeing pulses behind the last accepted one
  // (a pulse far ahead was wrong, or the clock went back), replacing the pulses after them.
  int reanchorAfterPulses = 3;
  // Accepted pulses kept (about 4.5 h at a 4 s spin), flagged-pulse windows kept.
  std::size_t maxPulses = 4096;
  std::size_t maxFlaggedPulses = 256;

  // Throws core::ConfigError naming the field ("frames.spin_phase.pulse_tolerance_rad", ...).
  void validate() const;
};

// What addPulse did with a pulse. Every pulse is counted under exactly one verdict.
enum class PulseVerdict : std::uint8_t {
  kAccepted,    // fits the model (or is the first pulse) and extends it
  kFlagged,     // disagrees with the model beyond the tolerance: counted, not used
  kNewSegment,  // starts a new segment: after a gap longer than maxBridgeS, or the last of
                // reanchorAfterPulses consecutive flagged pulses that agree with each other
  kOutOfOrder,  // not later than the last accepted pulse (duplicates included): dropped, unless
                // one of reanchorAfterPulses consecutive such pulses agreeing with each other
                // (then they replace the later pulses: kNewSegment for the last of them)
  kInvalid,     // reported period not finite or outside [minPeriodS, maxPeriodS]: dropped
};

struct PulseCounts {
  std::uint64_t accepted = 0;
  std::uint64_t flagged = 0;
  std::uint64_t newSegments = 0;  // kNewSegment verdicts
  std::uint64_t outOfOrder = 0;
  std::uint64_t invalid = 0;
};

// The spin phase at one time (ICD 9).
struct SpinPhase {
  double phiRad = 0.0;   // azimuth in SR2 of SRS X, in [0, 2 pi); NaN when flags has kNoSpinModel
  double periodS = 0.0;  // spin period used at this time; NaN when flags has kNoSpinModel
  core::QualityFlags flags = 0;  // kSpinPhaseExtrapolated, kSpinPhaseSuspect, kNoSpinModel
};

// phi(t) = phi0 + 2 pi n (t - t_a) / (t_b - t_a) between accepted pulses a and b that are n spins
// apart (n = 1, or round(gap/T) across missing pulses), so phi advances by exactly 2 pi n per
// interval and is phi0 at every accepted pulse. Elsewhere (after the last pulse, before the first,
// between segments) phi0 + 2 pi (t - t_p) / P from the nearest accepted pulse p, P the measured
// period of the interval next to p (the reported period for a segment of one pulse), flagged
// kSpinPhaseExtrapolated, up to maxExtrapolationS; beyond, and before any pulse, kNoSpinModel.
// Rules and their reasons: docs/frames.md, section 3.
//
// Stores: the accepted pulses (at most maxPulses, oldest dropped first), windows around the
// latest flagged pulses (at most maxFlaggedPulses), and the current run of flagged pulses that
// agree with each other (fewer than reanchorAfterPulses): memory is constant however long the
// stream. Delay: none of its own; a sample is interpolated once the pulse after it has arrived,
// extrapolated (and flagged) before. Not thread-safe: one instance per spacecraft.
class SpinPhaseModel {
 public:
  // Validates the configuration (throws core::ConfigError). phi0Rad: FrameChain::phi0Rad().
  SpinPhaseModel(const SpinPhaseModelConfig& config, double phi0Rad);

  // One sun pulse (ICD 5): the time the sensor crossed the spin-axis/Sun plane, and the period
  // reported with it in seconds. Pulses should come in time order: one not later than the last
  // accepted pulse is dropped (kOutOfOrder) unless it is the last of reanchorAfterPulses such
  // pulses agreeing with each other, which then replace the pulses after their first (a pulse far
  // ahead, corrupt or forged, or an on-board clock set back: it never freezes the model).
  PulseVerdict addPulse(core::Tt2000Ns t, double reportedPeriodS);

  // The phase at time t (rounded to the nanosecond by the caller).
  SpinPhase evaluate(core::Tt2000Ns t) const;
  // The phase at sample k of a uniform clock, from the exact rational sample time: use this one
  // for sample streams, so that no rounding of sample times to nanoseconds enters the phase.
  SpinPhase evaluate(const core::SampleClock& clock, std::int64_t k) const;
  // out[j] = evaluate(clock, k0 + j) for every j, bit for bit, at a fraction of the cost: the
  // interval holding a sample is searched once per run of samples inside it, the sample times
  // advance by integer steps (core::SampleCursor), the suspect windows are looked at only when
  // one overlaps the interval. k0 >= 0.
  void evaluate(const core::SampleClock& clock, std::int64_t k0, std::span<SpinPhase> out) const;

  // Forgets every pulse and count.
  void reset();
  // Forgets every pulse (not the counts): the clock that timed them was replaced (a confirmed time
  // step of the science stream, ICD 8 v1.2); the next pulse starts the model again.
  void forgetPulses();

  const PulseCounts& counts() const { return counts_; }
  // Retained history, for monitoring (bounded by the configuration).
  std::size_t storedPulses() const { return pulses_.size(); }
  std::size_t storedFlaggedWindows() const { return flagged_.size(); }
  // Residual of the latest pulse judged against the model, seconds: how far its gap lay outside
  // the n-spin range (0 before any was judged).
  double lastResidualS() const { return lastResidualS_; }

 private:
  struct Pulse {
    core::Tt2000Ns t = 0;        // pulse time
    double reportedPeriodS = 0;  // period reported with it
    std::int64_t turns = 0;      // whole spins since the previous pulse; 0 = first of a segment
  };
  struct FlagWindow {
    core::Tt2000Ns center = 0;  // flagged pulse time
    core::Tt2000Ns halfWidthNs = 0;
  };

  struct Fit {
    std::int64_t turns = 0;  // n = round(g / mean reported period)
    double residualS = 0;    // how far g lies outside [n min(T_a, T_b), n max(T_a, T_b)]
    bool ok = false;         // n >= 1 and |residual| within the tolerance
  };
  // How a pulse at tb with reported period periodB fits after pulse a (the acceptance rule).
  Fit judge(const Pulse& a, core::Tt2000Ns tb, double periodB) const;
  void push(const Pulse& p);
  PulseVerdict addBehind(const Pulse& p);  // a pulse not later than the last accepted one
  void startSegment(const std::vector<Pulse>& run);
  void flag(core::Tt2000Ns t);
  // Measured period of the interval ending at pulse i, or its reported period at a segment start.
  double periodEndingAt(std::size_t i) const;
  double periodStartingAt(std::size_t i) const;
  template <class SecondsFrom>
  SpinPhase evaluateAt(core::Tt2000Ns t, const SecondsFrom& secondsFrom) const;
  bool suspect(core::Tt2000Ns t) const;

  SpinPhaseModelConfig config_;            // validated settings
  double phi0Rad_ = 0.0;                   // ICD 9 phi0
  core::Tt2000Ns maxExtrapolationNs_ = 0;  // config_.maxExtrapolationS in nanoseconds
  std::deque<Pulse> pulses_;               // accepted pulses in time order, at most maxPulses
  std::deque<FlagWindow> flagged_;         // flagged pulses in time order, at most maxFlaggedPulses
  std::vector<Pulse> candidates_;  // consecutive flagged pulses agreeing with each other, turns set
  core::Tt2000Ns maxHalfWidthNs_ = 0;  // widest window in flagged_ (search bound)
  std::vector<Pulse>
      behind_;           // consecutive pulses behind the last accepted one, agreeing, turns set
  bool pruned_ = false;  // pulses were dropped: no model before pulses_.front()
  double lastResidualS_ = 0.0;  // see lastResidualS()
  PulseCounts counts_;          // verdict counters
  // evaluate(): the index of the first pulse after the last time evaluated, a search hint only
  // (checked at each use, so any change of pulses_ leaves it merely stale).
  mutable std::size_t hint_ = 0;
};

}  // namespace staff::frames
