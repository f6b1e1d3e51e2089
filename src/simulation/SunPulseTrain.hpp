// SunPulseTrain: the simulated spacecraft's sun pulses (drift, jitter, drop-outs) and the spin
// phase they define (ICD 9), generated lazily so that a scenario of any length needs constant
// memory.
#pragma once

#include <cstdint>
#include <deque>

#include "core/Time.hpp"
#include "simulation/RandomStream.hpp"
#include "simulation/ScenarioSpec.hpp"

namespace staff::simulation {

struct SunPulse {
  std::int64_t number = 0;     // 0 for the first pulse of the scenario
  core::Tt2000Ns time = 0;     // on a CUC tick: exactly what the packet carries
  std::uint32_t periodUs = 0;  // reported spin period (the model period at the ideal crossing)
  bool sent = true;            // false: dropped (no packet), the rotation still happened
};

// Ideal crossings: tau_0 = start + firstPulseS and, with T(t) = T0 + d (t - start), one turn
// later tau_{k+1} = tau_k + T(tau_k) (e^d - 1) / d (the integral of dt / T(t) over a turn is 1).
// Pulse times: tau_k plus Gaussian jitter (clipped at 4 sigma), rounded to the CUC tick (ICD 3).
//
// The rotation is defined BY these pulse times, dropped ones included: between pulses k and k+1
// phi(t) = phi0 + 2 pi (t - t_k) / (t_{k+1} - t_k), the ICD 9 rule, so that a calibration given
// every pulse despins exactly; before the first pulse phi is extrapolated with the first interval.
// Jitter therefore models an irregular rotation that the pulses measure exactly, not a sun-sensor
// timing error (docs/simulation.md). A dropped pulse leaves the pipeline to bridge two turns.
//
// Stores the pulses not yet released (a window around the processing time, a few spins for any
// scenario length) and two random streams. Not thread-safe.
class SunPulseTrain {
 public:
  SunPulseTrain(const SpinSpec& spin, core::Tt2000Ns start, std::uint64_t seed, double phi0Rad);

  // Generates pulses until one lies after t (so that phase(t) is an interpolation).
  void ensureThrough(core::Tt2000Ns t);
  // Spin phase at sample j of `clock` (exact rational time), in [0, 2 pi). Requires
  // ensureThrough() past that time and that no pulse it needs was released. `cursor` is a hint
  // (the index into the stored pulses where the previous query ended), updated.
  double phaseAt(const core::SampleClock& clock, std::int64_t j, std::size_t& cursor) const;

  // The stored pulses in time order (the front ones may have been emitted already).
  const std::deque<SunPulse>& pulses() const { return pulses_; }
  // Forgets pulses that end before t (keeping the one at or before t); shifts cursors by the
  // number returned.
  std::size_t releaseBefore(core::Tt2000Ns t);

 private:
  void generate();

  SpinSpec spin_;                // validated settings
  core::Tt2000Ns start_ = 0;     // scenario start
  double phi0Rad_ = 0.0;         // ICD 9 phi0 of the spacecraft's chain
  RandomStream jitter_;          // pulse time jitter
  RandomStream dropout_;         // which pulses are dropped
  double nextIdealS_ = 0.0;      // tau of the next pulse to generate, seconds from start
  std::int64_t nextNumber_ = 0;  // its number
  std::deque<SunPulse> pulses_;  // generated, not released; time order
};

}  // namespace staff::simulation
