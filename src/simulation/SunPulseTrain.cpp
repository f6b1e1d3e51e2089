// Sun pulses and the spin phase of the simulated spacecraft.
#include "simulation/SunPulseTrain.hpp"

#include <algorithm>
#include <cmath>

#include "core/Error.hpp"

namespace staff::simulation {

SunPulseTrain::SunPulseTrain(const SpinSpec& spin, core::Tt2000Ns start, std::uint64_t seed,
                             double phi0Rad)
    : spin_(spin),
      start_(start),
      phi0Rad_(phi0Rad),
      jitter_(seed, "sun_pulse_jitter"),
      dropout_(seed, "sun_pulse_dropout"),
      nextIdealS_(spin.firstPulseS) {}

void SunPulseTrain::generate() {
  const double d = spin_.periodDriftSPerS;
  const double periodHere = spin_.periodS + d * nextIdealS_;
  double jitter = 0.0;
  if (spin_.jitterRmsS > 0.0) jitter = std::clamp(jitter_.normal(), -4.0, 4.0) * spin_.jitterRmsS;
  const auto ideal =
      start_ + static_cast<core::Tt2000Ns>(std::llround((nextIdealS_ + jitter) * 1e9));
  const auto cuc = core::tt2000ToCuc(ideal);
  STAFF_ASSERT(cuc.has_value(), "sun pulse inside the CUC range (validated scenario)");
  SunPulse p;
  p.number = nextNumber_++;
  p.time = core::cucToTt2000(*cuc);
  p.periodUs = static_cast<std::uint32_t>(std::llround(periodHere * 1e6));
  p.sent = !dropout_.bernoulli(spin_.dropoutProbability);
  STAFF_ASSERT(pulses_.empty() || p.time > pulses_.back().time,
               "pulses in time order (jitter << period)");
  pulses_.push_back(p);
  const double turn = d == 0.0 ? periodHere : periodHere * std::expm1(d) / d;
  nextIdealS_ += turn;
}

void SunPulseTrain::ensureThrough(core::Tt2000Ns t) {
  while (pulses_.size() < 2 || pulses_.back().time <= t) generate();
}

double SunPulseTrain::phaseAt(const core::SampleClock& clock, std::int64_t j,
                              std::size_t& cursor) const {
  STAFF_ASSERT(pulses_.size() >= 2, "pulses generated before the phase is asked");
  const core::Tt2000Ns t = clock.timeNs(j);
  std::size_t i = std::min(cursor, pulses_.size() - 2);
  while (i > 0 && pulses_[i].time > t) --i;
  while (i + 2 < pulses_.size() && pulses_[i + 1].time <= t) ++i;
  STAFF_ASSERT(pulses_[i + 1].time > t || i + 2 == pulses_.size(),
               "ensureThrough() called for this time");
  STAFF_ASSERT(pulses_[i].time <= t || pulses_[i].number == 0,
               "pulse needed for this time already released");
  cursor = i;
  // ICD 9: phi = phi0 + 2 pi (t - t_k) / (t_{k+1} - t_k), with the exact rational sample time.
  const double fromPulse = clock.secondsFrom(pulses_[i].time, j);
  const double interval = static_cast<double>(pulses_[i + 1].time - pulses_[i].time) * 1e-9;
  const double turns = fromPulse / interval;
  double phi = phi0Rad_ + 2.0 * std::numbers::pi * (turns - std::floor(turns));
  phi = std::fmod(phi, 2.0 * std::numbers::pi);
  return phi < 0.0 ? phi + 2.0 * std::numbers::pi : phi;
}

std::size_t SunPulseTrain::releaseBefore(core::Tt2000Ns t) {
  std::size_t n = 0;
  while (pulses_.size() > 2 && pulses_[1].time <= t) {
    pulses_.pop_front();
    ++n;
  }
  return n;
}

}  // namespace staff::simulation
