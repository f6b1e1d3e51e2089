// FieldModel: the magnetic field the simulated spacecraft flies through, in GSE, as a continuous
// function of time: DC field (slow rotation, reversal), coherent waves, broadband turbulence.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <span>
#include <vector>

#include "simulation/ScenarioSpec.hpp"

namespace staff::simulation {

// Times are seconds from the scenario start. Everything is deterministic once built (the
// turbulence's random frequencies and phases are drawn in the constructor from the seed), so the
// field can be evaluated at any time, in any order, any number of times: the forward model asks
// for overlapping blocks and the truth for the sample instants, and both see the same field.
//
// DC field: B0(t) = Rot(axis, rate t) level + sum of the ramps' change s(t) (RampSpec), times
// 1 - (1 + afterScale) h(t) for a reversal, h the raised cosine 0.5 (1 - cos(pi (t - at) /
// duration)) across the reversal.
// Waves: b(t) = env(t) A Re((e1 - i s e2) e^{i (2 pi f t + phase)}), s = 0 linear, +-1 circular
// geometry from B0 at the wave's start: k at theta_kb from b0 = B0/|B0|, azimuth phi from the
// plane (b0, GSE X); linear: e1 in the plane normal to k at oscillation_angle from the projection
// of b0 (or of the azimuth reference when k is along b0); circular: (e1, e2, sign(k.b0) k) right
// handed, s = +1 for RIGHT (e1 cos + e2 sin: the electrons' sense about b0), -1 for LEFT.
// Turbulence: each GSE component a sum of random-phase tones, tonesPerDecade bands of equal width
// in log f between fMin and fMax, one tone per band at a random frequency inside it, amplitude
// sqrt(2 P(f) df) with P(f) = level (f / 1 Hz)^-index: the band-averaged one-sided PSD is P.
//
// Stores the wave geometries and the tones (a few hundred); immutable after construction; the
// const methods may be called from several threads.
class FieldModel {
 public:
  // fMaxHz: the highest frequency the turbulence may reach when its own f_max_hz is 0.
  FieldModel(const ScenarioSpec& spec, double fMaxHz);

  // DC field B0(t), GSE nT.
  Eigen::Vector3d dcGse(double tS) const;
  // Sum of the coherent waves below bandLimitHz, GSE nT. The forward model passes 0.45 x the
  // oversampled rate of the current segment: content above it is left out of that segment (and
  // of its truth), where the analogue low-pass would have attenuated it below 1e-6 anyway.
  Eigen::Vector3d wavesGse(double tS, double bandLimitHz) const;
  // Adds the turbulence tones below bandLimitHz at t0S + i dtS (i < out.size()) to out, GSE nT
  // (phasor recurrence).
  void addTurbulence(double t0S, double dtS, double bandLimitHz,
                     std::span<Eigen::Vector3d> out) const;
  // The turbulence at one time (slow reference of addTurbulence, for tests).
  Eigen::Vector3d turbulenceGse(double tS, double bandLimitHz) const;

  struct WaveGeometry {
    Eigen::Vector3cd amplitude;  // complex amplitude vector A (e1 - i s e2), GSE nT
    double frequencyHz = 0.0;
    double phaseRad = 0.0;
    double startS = 0.0, stopS = 0.0, rampS = 0.0;
  };
  const std::vector<WaveGeometry>& waves() const { return waves_; }
  std::size_t toneCount() const { return tones_.size(); }

 private:
  struct Tone {
    int component = 0;  // GSE axis
    double frequencyHz = 0.0;
    double amplitudeNt = 0.0;
    double phaseRad = 0.0;
  };
  static double envelope(const WaveGeometry& w, double tS);

  DcFieldSpec dc_;                   // level, rotation, ramps, reversal
  Eigen::Vector3d axis_;             // unit rotation axis
  double rateRadPerS_ = 0.0;         // rotation rate
  std::vector<WaveGeometry> waves_;  // one per scenario wave
  std::vector<Tone> tones_;          // turbulence tones, all components
};

}  // namespace staff::simulation
