// Power spectral density by Welch's method (Hann window, 50% overlap), one-sided, in units^2/Hz:
// the spectra topic of staffd (paper Sect. 6.3: spectra from the calibrated waveform).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "calibration/Fft.hpp"

namespace staff::calibration {

// Accumulates three components over an interval; segments containing a non-finite sample are left
// out. Stores one partial segment of nfft samples per component and the running sums of |X|^2.
// Not thread-safe.
class WelchPsd {
 public:
  WelchPsd(int nfft, double sampleRateHz);

  // Appends one vector sample (NaN allowed: the segment containing it is dropped).
  void add(const std::array<double, 3>& v);
  // Number of complete segments averaged so far.
  int segments() const { return segments_; }
  // One-sided PSD per component at frequencies k fs / nfft, k = 0..nfft/2, then starts afresh.
  struct Result {
    std::vector<double> frequencyHz;
    std::array<std::vector<double>, 3> psd;
    int segments = 0;
  };
  Result take();
  // Forgets everything (a segment boundary: no segment spans two data segments).
  void reset();
  int nfft() const { return nfft_; }

 private:
  void transformSegment();

  int nfft_;
  double fs_;
  RealFft fft_;
  std::vector<double> window_;                 // Hann, nfft
  double windowPower_ = 0.0;                   // sum of w^2
  std::array<std::vector<double>, 3> buffer_;  // the current segment, filled to fill_
  int fill_ = 0;
  bool bad_ = false;                        // the current segment holds a non-finite sample
  std::array<std::vector<double>, 3> sum_;  // sum over segments of |X_k|^2, nfft/2 + 1
  int segments_ = 0;
  AlignedBuffer<double> in_;                 // FFT input
  AlignedBuffer<std::complex<double>> out_;  // FFT output
};

}  // namespace staff::calibration
