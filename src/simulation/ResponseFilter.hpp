// ResponseFilter: a continuous-time transfer function (and shaped sensor noise) applied to
// oversampled signals in the frequency domain, block by block with overlap (overlap-save).
#pragma once

#include <array>
#include <complex>
#include <functional>
#include <span>
#include <vector>

#include "calibration/Fft.hpp"
#include "calibration/InstrumentModel.hpp"

namespace staff::simulation {

// For a linear time-invariant system with response H(f) and an input band-limited to the rate F
// of the samples, the output samples are the input convolved with g, the sequence whose
// discrete-time Fourier transform is H on (-F/2, F/2). Multiplying a length-L DFT by H at the bins
// convolves circularly with g periodised over L; when g has decayed below rounding after `history`
// samples (and before `lookahead` samples of negative time, the band-limit ringing), the outputs
// from position history to L - lookahead of each block are exact linear convolutions. Blocks
// therefore overlap by history + lookahead samples: each block reads L samples and writes the
// V = L - history - lookahead in its middle.
//
// Noise: a unit white sequence w at rate F has one-sided PSD 2 / F, so adding G w with
// G(f) = H(f) b_n(f) sqrt(F / 2) gives an output whose input-referred density is b_n(f).
//
// Stores the plan, H and G at the L/2 + 1 bins per component and two work buffers (O(L));
// allocates nothing in apply(). Not thread-safe (the work buffers).
class ResponseFilter {
 public:
  using Response = std::function<std::complex<double>(int component, double frequencyHz)>;
  using NoiseDensity = std::function<double(int component, double frequencyHz)>;

  // `response` H per component (V/nT), `noise` b_n per component (nT/sqrt(Hz); empty = none),
  // evaluated once at the bins. fftLength a power of two > history + lookahead.
  ResponseFilter(double rateHz, int history, int lookahead, int fftLength, const Response& response,
                 const NoiseDensity& noise);

  int fftLength() const { return fft_.size(); }
  int history() const { return history_; }
  int lookahead() const { return lookahead_; }
  int validPerBlock() const { return fft_.size() - history_ - lookahead_; }
  bool hasNoise() const { return hasNoise_; }

  // One block of one component: in and white hold L samples (white ignored without noise); out
  // receives the V outputs for input positions history .. history + V - 1.
  void apply(int component, std::span<const double> in, std::span<const double> white,
             std::span<double> out);

  // Samples of history that contain the impulse response of the model to exp(-tailTimeConstants)
  // of its peak: the slowest pole's time constant (high-pass, coil corner or the Butterworth
  // low-pass's slowest-decaying pole pair) times tailTimeConstants, at rateHz.
  static int historyFor(const calibration::InstrumentModelParams& p, double rateHz,
                        double tailTimeConstants);

 private:
  calibration::RealFft fft_;  // length L
  int history_ = 0;           // P
  int lookahead_ = 0;         // Q
  bool hasNoise_ = false;
  std::array<std::vector<std::complex<double>>, 3> h_;      // H at the bins, divided by L
  std::array<std::vector<std::complex<double>>, 3> g_;      // G at the bins, divided by L
  calibration::AlignedBuffer<double> time_;                 // L reals
  calibration::AlignedBuffer<std::complex<double>> spec_;   // L/2 + 1 bins
  calibration::AlignedBuffer<std::complex<double>> spec2_;  // L/2 + 1 bins (noise)
};

}  // namespace staff::simulation
