// The least-squares fit of each window (paper Sect. 6.3.2, "Cleaning raw waveforms"; Sect. 5.5):
// the same decision rules and solve for the reference and the streaming calibrator.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>

#include "calibration/CalibrationParams.hpp"
#include "core/QualityFlags.hpp"

namespace staff::calibration {

// Sums over one window of u_j m_j b_j b_j^T and u_j m_j v_j b_j with b = [1, cos phi, sin phi],
// u the fit weights (w or 1) and m the fit mask (in segment, not slew-limited or saturated).
struct WindowSums {
  Eigen::Matrix3d gram = Eigen::Matrix3d::Zero();
  std::array<Eigen::Vector3d, 3> moments{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                         Eigen::Vector3d::Zero()};
  std::int64_t validCount = 0;  // samples with m = 1
  std::int64_t phaseCount = 0;  // of those, samples with a known fit phase
};

struct WindowFit {
  std::array<Eigen::Vector3d, 3> theta{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                       Eigen::Vector3d::Zero()};  // per component, on [1, cos, sin]
  bool spinFitted = false;
  core::QualityFlags flags = 0;  // kNoSpinFit when the spin tone was asked for but not fitted
};

// Rules: kNone fits nothing. kMean fits the weighted mean when any sample is valid. kSpinTone fits
// [1, cos, sin] when the window has at least one spin period of valid samples (ceil(T fs)), every
// valid sample has a phase, the period is known and the normal matrix is well conditioned
// (reciprocal condition number above 1e-10); otherwise it falls back to the mean and flags
// kNoSpinFit.
// The 3x3 normal equations are solved by an unpivoted Cholesky factorisation written out (the
// Gram matrix of a fit that passes the rules is symmetric positive definite), and the condition
// test uses the exact 1-norm reciprocal condition number from the explicit inverse. Once per
// window in both calibrators; perf/callgrind showed Eigen's general LDLT + rcond estimate + three
// solves at about 40 % of the CAA HBR streaming deconvolver (docs/performance.md).
WindowFit solveWindowFit(const WindowSums& sums, FitModel model, double periodS,
                         double sampleRateHz);

// The same rules with Eigen's pivoted LDLT and its rcond() estimate: the slow, obviously correct
// reference of solveWindowFit (tests/calibration/WindowFit_test.cpp, the spin-fit benchmark). The
// estimate bounds the true reciprocal condition number from above, so a matrix within a small
// factor of the 1e-10 limit may be accepted here and rejected by solveWindowFit.
WindowFit solveWindowFitLdlt(const WindowSums& sums, FitModel model, double periodS,
                             double sampleRateHz);

}  // namespace staff::calibration
