// The paper's continuous calibration, window by window (paper Sect. 6.4.1, steps of 6.3.2): slow
// and obviously correct, kept as the oracle the streaming deconvolver is tested against.
#pragma once

#include <span>
#include <vector>

#include "calibration/CalSample.hpp"
#include "calibration/Calibration.hpp"

namespace staff::calibration {

// For each window k (start s = k Nshift - firstKept, Nkern samples):
//   1. volts (given); samples outside the segment are zero;
//   2. least-squares fit of [1, cos phi, sin phi] (or the mean) over the window's valid samples,
//      weighted by the fit weight u (w, the fit window's gaussian, or uniform), subtracted from the
//      samples in the segment; with a fit span, on sum_m c_m x the fit sums of the windows k + m S
//      in the segment (the window's own where that cannot be fitted);
//   3. windowed-inverse kernels (the paper): multiplied by w, FFT, divided by alpha(f_n) for
//      f_cut <= |f_n| <= f_max and zeroed elsewhere (Nyquist bin made real), inverse FFT; the real
//      part at the Nshift central points is kept. Least-squares kernels: the Nshift central points
//      are the direct convolutions sum_j g^(c)_j r_j. The window then advances by Nshift.
// Every sample of the segment gets an output; EDGE marks outputs whose window leaves the segment.
// Stateless; thread-safe.
class ReferenceCalibrator {
 public:
  explicit ReferenceCalibrator(const Calibration& calibration);
  std::vector<CalOutputSample> calibrate(std::span<const CalInputSample> segment) const;

 private:
  const Calibration& cal_;
};

}  // namespace staff::calibration
